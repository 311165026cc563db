"""examples/flight_family.py without flying: the flights it would fly, the seeded draws, the status
of a flight, the journal and --resume, the criteria of the summary, the table, the workers'
timeouts, and its bad options (one line, exit status 2)."""
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tpv_sym.errors import ParameterError

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))
import flight_family as ff  # noqa: E402


def test_every_vehicle_case_and_seed_is_flown_by_both_controllers_and_the_paper_law_on_its_subset():
    todo = ff.jobs()
    assert len(todo) == len(set(todo))
    cases = {(s, v, c, seed) for s, v, c, seed, _ in todo}
    n_cases = (len(ff.ROTORPY_VEHICLES) * len(ff.CASES) + len(ff.CRAZYFLOW_DRONES) * (len(ff.CASES) - 1)) * len(ff.SEEDS)
    assert len(cases) == n_cases                            # crazyflow has no 'rest': every flight takes off
    assert not any(s == "crazyflow" and c == "rest" for s, _, c, _ in cases)
    for key in cases:
        assert key + ("tpv_sym",) in todo and key + ("reference",) in todo
    paper = [j for j in todo if j[4] == "paper"]
    assert paper and all(j[2] in ff.PAPER_CASES and j[3] == ff.SEEDS[0] for j in paper)
    assert {j[1] for j in paper} == set(ff.ROTORPY_VEHICLES + ff.CRAZYFLOW_DRONES)
    sub = ff.jobs(["rotorpy"], ["hover", "noise"], [3, 4], ["hummingbird"], ["noise"], [4])
    assert sub == [("rotorpy", "hummingbird", "hover", 3, "tpv_sym"), ("rotorpy", "hummingbird", "hover", 3, "reference"),
                   ("rotorpy", "hummingbird", "hover", 4, "tpv_sym"), ("rotorpy", "hummingbird", "hover", 4, "reference"),
                   ("rotorpy", "hummingbird", "noise", 3, "tpv_sym"), ("rotorpy", "hummingbird", "noise", 3, "reference"),
                   ("rotorpy", "hummingbird", "noise", 4, "tpv_sym"), ("rotorpy", "hummingbird", "noise", 4, "reference"),
                   ("rotorpy", "hummingbird", "noise", 4, "paper")]
    order = ff.flying_order(todo, list(ff.SEEDS))
    assert sorted(order) == sorted(todo)
    first_paper = next(i for i, j in enumerate(order) if j[4] == "paper")
    assert all(j[4] == "paper" for j in order[first_paper:])          # the paper's law last
    seeds = [j[3] for j in order[:first_paper]]
    assert seeds == sorted(seeds)                                      # a run cut short misses whole seeds


def test_draws_depend_on_case_and_seed_only_and_stay_in_their_ranges():
    a, b = ff.draws("hover", 1), ff.draws("hover", 1)
    assert a == b
    assert ff.draws("hover", 2) != a and ff.draws("wind", 1) != a
    for case in ff.CASES:
        for seed in range(20):
            d = ff.draws(case, seed)
            r = math.hypot(*d["offset"][:2])
            assert 0.2 <= r <= 0.5 and abs(d["offset"][2]) <= 0.3
            assert abs(d["yaw0"]) <= math.pi / 2 and abs(d["wind_direction"]) <= math.pi


def test_status_of_a_flight():
    ok = {"fly_away": False, "exit": "TIMEOUT", "law_at_end": True}
    assert ff.status(ok) == "ok"
    assert ff.status({**ok, "fly_away": True}) == "fly-away"
    assert ff.status({**ok, "exit": "COLLISION"}) == "crash"
    assert ff.status(ok, crashed_on_floor=True) == "crash"
    assert ff.status({**ok, "law_at_end": False}) == "unhealthy"
    assert ff.status({"fly_away": False, "exit": "TIMEOUT"}) == "ok"       # the reference: no supervisor


def test_late_saturation_and_estimate_drift():
    t = np.arange(0, 10, 0.01)
    sat = (t > 6) & (t < 7.5)
    frac, run = ff.late_saturation(t, sat, 5.0)
    assert frac == pytest.approx(0.3, abs=0.01) and run == pytest.approx(1.5, abs=0.02)
    settled = np.column_stack([1 - np.exp(-t), 2 + 0 * t, 1e-4 * t])     # a tiny estimate's drift: no growth
    growing = np.column_stack([1 + t, 2 + 0 * t])
    projected = np.column_stack([1 + 0 * t, 1 + 0 * t, 1 + 0 * t, np.sin(t)])  # theta_bar_hat (38) is projected
    assert ff.estimate_drift(t, projected) == (0.0, False)
    drift, grows = ff.estimate_drift(t, settled)
    assert drift < 0.01 and not grows
    drift, grows = ff.estimate_drift(t, growing)
    assert drift > ff.DRIFT and grows
    assert ff.estimate_drift(t, np.column_stack([t, np.full_like(t, np.nan)])) == (math.inf, True)


def test_the_rising_estimate_is_named_with_its_projection_bound():
    from tpv_sym import Params
    t = np.arange(0, 10, 0.01)
    est = np.column_stack([1 + 0 * t, 1 + 0 * t, 0.02 * t, 1 + 0 * t, 0 * t, 0 * t])   # mu1_hat (37) rising
    bounded = Params().replace(mu1_hat_bound=0.8)
    assert ff.rising_estimate(t, est, bounded) == ("mu1_hat", pytest.approx(0.02 * t[-1] / 0.8))
    assert ff.rising_estimate(t, est, Params()) == ("mu1_hat", None)        # the paper's (37): no bound
    assert ff.rising_estimate(t, np.column_stack([1 + t, 1 + 0 * t]), bounded) == ("kappa1", None)
    assert ff.rising_estimate(t, 1 + 0 * est) == (None, None)
    rows = _family([1], [1], drift=0.2, growing=True)
    rows[0].update(estimate_rising="mu1_hat", estimate_bound_fraction=0.25)
    crit = ff.criteria(ff.pair(rows))[2]
    assert crit[1] and "towards its projection bound on 1 (mu1_hat 1; at the end at 0.25 of the bound)" in crit[2] \
        and "without a bound on 0" in crit[2]
    rows[0].update(estimate_bound_fraction=None)                            # no bound: not met
    crit = ff.criteria(ff.pair(rows))[2]
    assert not crit[1] and "without a bound on 1 (mu1_hat 1)" in crit[2]
    assert "(mu1_hat)" in ff.markdown(ff.pair(rows))


def _row(sim="rotorpy", v="crazyflie", case="hover", seed=1, ctl="tpv_sym", status="ok", err=0.01, rate=1.0,
         sat=0.0, est=2.0, drift=0.0, growing=False):
    return {"sim": sim, "vehicle": v, "case": case, "seed": seed, "controller": ctl, "status": status,
            "rms_error_late": err, "command_rate_mean": rate, "command_rate": rate, "rotor_saturation_late": sat,
            "saturated_run_s": 0.0, "estimates_max": est, "estimates_drift": drift, "estimates_growing": growing,
            "saturated_fraction": 0.0,
            "hold_fraction": 0.0, "envelope": 1.0}


def _family(tpv_err, ref_err, **kw):
    rows = []
    for i, (a, b) in enumerate(zip(tpv_err, ref_err)):
        rows.append(_row(seed=i, err=a, **kw))
        rows.append(_row(seed=i, ctl="reference", err=b))
    return rows


def test_criteria_are_met_or_not_as_the_numbers_say():
    met = {name: ok for name, ok, _ in ff.criteria(ff.pair(_family([1, 1, 2], [2, 2, 1])))}
    assert all(met.values()), met
    crit = ff.criteria(ff.pair(_family([1, 1, 4], [2, 2, 1])))        # one case 4x the reference
    assert not crit[1][1] and "worst 4" in crit[1][2]
    crit = ff.criteria(ff.pair(_family([2, 2, 0.5], [1, 1, 1])))      # better on one case of three: not "most"
    assert not crit[1][1]
    rows = _family([1, 1], [2, 2])
    rows[0]["status"] = "error: worker died (exit code -9)"
    rows[2].update(sat=0.0, rotor_saturation_late=0.9)
    crit = ff.criteria(ff.pair(rows))
    assert not crit[0][1] and "error 1" in crit[0][2]
    assert not crit[1][1] and "1 of them tpv_sym not ok" in crit[1][2]
    assert not crit[3][1]
    rows = _family([1], [1], drift=0.5, growing=True, rate=5.0)
    crit = ff.criteria(ff.pair(rows))
    assert not crit[2][1] and not crit[4][1] and "worst 5" in crit[4][2]


def test_table_spans_the_seeds_and_the_summary_names_missing_cases(tmp_path):
    rows = _family([0.001, 0.002], [0.002, 0.002]) + [_row(seed=0, ctl="paper", err=0.003)]
    table = ff.markdown(ff.pair(rows))
    line = [ln for ln in table.splitlines() if "| hover |" in ln]
    assert len(line) == 1 and "| 0,1 |" in line[0] and "1–2 | 2 |" in line[0] and "| ok, 3 (seed 0) |" in line[0]
    expected = ff.jobs(["rotorpy"], ["hover", "wind"], [0, 1], ["crazyflie"], [])
    text = ff.summary(rows, expected=expected)
    assert "INCOMPLETE" in text and "rotorpy/crazyflie/wind" in text and "hover" not in text.splitlines()[0]
    assert "INCOMPLETE" not in ff.summary(rows, expected=[j for j in expected if j[2] == "hover"])


def test_beyond_the_envelope_is_judged_by_the_path_error_where_both_have_it():
    rows = [_row(case="beyond", err=0.5), _row(case="beyond", ctl="reference", err=0.1)]
    assert ff.pair(rows)[0]["error"] == "time" and ff.pair(rows)[0]["err_ratio"] == pytest.approx(5)
    rows[0].update(path_error_late=0.004, lag_end=2.5)
    rows[1].update(path_error_late=0.04, lag_end=None)
    p = ff.pair(rows)[0]
    assert p["error"] == "path" and p["err_ratio"] == pytest.approx(0.1) and p["tpv_time_err_mm"] == 500
    assert "| beyond (path error; lag 2.5 s) |" in ff.markdown([p])


def test_journal_keeps_finished_flights_and_resume_skips_them(tmp_path):
    j = ff.Journal(tmp_path, {"t_final": 10.0}, resume=False)
    j.write()
    j.add(_row(err=float("nan")))
    j.add(_row(ctl="reference", status="timeout: stopped after 5 s"))
    lines = (tmp_path / ff.Journal.NAME).read_text().splitlines()
    assert json.loads(lines[0]) == {"settings": {"t_final": 10.0}} and len(lines) == 3
    again = ff.Journal(tmp_path, {"t_final": 10.0}, resume=True)
    assert again.done(("rotorpy", "crazyflie", "hover", 1, "tpv_sym")) and again.done(
        ("rotorpy", "crazyflie", "hover", 1, "reference"))
    assert not again.done(("rotorpy", "crazyflie", "hover", 2, "tpv_sym"))
    assert math.isnan(again.rows[("rotorpy", "crazyflie", "hover", 1, "tpv_sym")]["rms_error_late"])
    assert not ff.Journal(tmp_path, {"t_final": 10.0}, resume=False).rows     # without --resume: a fresh start
    with pytest.raises(ParameterError, match="t_final = 10.0, not 4.0"):
        ff.Journal(tmp_path, {"t_final": 4.0}, resume=True)
    with pytest.raises(ParameterError, match=r"with --switches \{\}, not \{'theta_gate': True\}"):
        ff.Journal(tmp_path, {"t_final": 10.0, "switches": {"theta_gate": True}}, resume=True)
    (tmp_path / ff.Journal.NAME).write_text("not json\n")
    with pytest.raises(ParameterError, match="not a flight journal"):
        ff.Journal(tmp_path, {"t_final": 10.0}, resume=True)


def test_dry_run_with_resume_lists_only_the_flights_left(tmp_path, capsys):
    argv = ["--out", str(tmp_path), "--sims", "rotorpy", "--vehicles", "crazyflie", "--cases", "hover",
            "--seeds", "1,2", "--paper-cases", "none"]
    j = ff.Journal(tmp_path, {"t_final": 10.0}, resume=False)
    j.add(_row(seed=1))
    j.add(_row(seed=1, ctl="reference"))
    assert ff.main(argv + ["--dry-run", "--resume"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == ["rotorpy crazyflie hover 2 tpv_sym", "rotorpy crazyflie hover 2 reference",
                   "2 flights to fly (2 of 4 already in the journal)"]
    assert ff.main(argv + ["--dry-run"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "4 flights to fly (0 of 4 already in the journal)"
    assert ff.main(argv + ["--dry-run", "--resume", "--controllers", "tpv_sym"]) == 0
    assert capsys.readouterr().out.splitlines() == ["rotorpy crazyflie hover 2 tpv_sym",
                                                    "1 flights to fly (1 of 2 already in the journal)"]


# flights for run_jobs, in this module so that the spawned workers import them
def fake_flight(job, t_final, **options):
    if job[4] == "hang":
        time.sleep(120)
    if job[4] == "die":
        os._exit(3)
    if job[4] == "raise":
        return ff.run_job(("nowhere",) + tuple(job[1:]), t_final)      # run_job turns an exception into a row
    return {**dict(zip(ff.KEY, job)), "status": "ok", "rms_error_late": 0.01}


def test_a_hanging_or_dying_flight_is_a_row_and_the_run_goes_on():
    todo = [("rotorpy", "v", "c", 1, "hang"), ("rotorpy", "v", "c", 1, "die"), ("rotorpy", "v", "c", 1, "ok"),
            ("rotorpy", "v", "c", 2, "ok"), ("crazyflow", "v", "c", 1, "raise")]
    rows = []
    t0 = time.monotonic()
    ff.run_jobs(todo, 1.0, 2, 2.0, rows.append, flight=fake_flight)
    assert time.monotonic() - t0 < 60
    st = {r["controller"] + str(r["seed"]): r["status"] for r in rows}
    assert len(rows) == 5
    assert st["hang1"].startswith("timeout") and st["die1"] == "error: worker died (exit code 3)"
    assert st["ok1"] == st["ok2"] == "ok"
    assert st["raise1"].startswith("error: ")


@pytest.mark.parametrize("args, says", [
    (["--sims", "gazebo"], "--sims: gazebo not among rotorpy, crazyflow"),
    (["--cases", "loop"], "--cases: loop not among"),
    (["--vehicles", "x"], "--vehicles: x not among"),
    (["--seeds", "1,a"], "--seeds: '1,a' is not"),
    (["--seeds", "1,1"], "must be distinct"),
    (["--paper-seeds", "3"], "--paper-seeds: [3] must be among --seeds [1, 2]"),
    (["--workers", "0"], "--workers: 0 is out of range"),
    (["--t-final", "nan"], "--t-final: nan is out of range"),
    (["--t-final", "1e308"], "--t-final: 1e+308 is out of range"),
    (["--timeout", "-1"], "--timeout: -1.0 is out of range"),
    (["--factor", "0.5"], "--factor: 0.5 is out of range"),
    (["--beyond-factor", "0"], "--beyond-factor: 0.0 is out of range"),
    (["--time-scaling", "maybe"], "--time-scaling: invalid choice: 'maybe'"),
    (["--controllers", "pid"], "--controllers: pid not among tpv_sym, reference, paper"),
    (["--frobnicate"], "unrecognized arguments: --frobnicate"),
    (["--switches", "theta_gate=yes"], "--switches: 'theta_gate=yes' is not NAME=on|off"),
    (["--switches", "k1=on"], "--switches: 'k1=on' is not NAME=on|off"),
    (["--switches", "theta_gate=on,theta_gate=off"], "(each once)"),
])
def test_bad_options_are_one_line_and_exit_2(args, says, capsys):
    with pytest.raises(SystemExit) as e:
        ff.main(["--dry-run", *args])
    out = capsys.readouterr()
    assert e.value.code == 2 and out.out == ""
    assert len(out.err.strip().splitlines()) == 1 and says in out.err, out.err


def test_bad_out_is_one_line_from_the_command_line(tmp_path):
    (tmp_path / "f").write_text("")
    for args in (["--out", str(tmp_path / "f")], ["--sims", "gazebo"]):
        r = subprocess.run([sys.executable, str(ROOT / "examples" / "flight_family.py"), *args, "--cases", "hover"],
                           capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
        assert r.returncode == 2 and r.stdout == "" and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert args[0] in r.stderr


_DRIVER = '''
import os, sys, time
sys.path.insert(0, {examples!r})
import flight_family as ff


def fake(job, t_final, beyond=1.5, time_scaling="auto"):
    open(os.path.join({pids!r}, str(os.getpid())), "w").close()
    time.sleep(0.25)
    return {{**dict(zip(ff.KEY, job)), "status": "ok", "rms_error_late": 0.01 * job[3], "wall_s": 0.25}}


if __name__ == "__main__":
    ff.run_job = fake
    sys.exit(ff.main(sys.argv[1:]))
'''
_ARGS = ["--sims", "rotorpy", "--vehicles", "crazyflie,hummingbird", "--cases", "hover,circle,wind", "--seeds", "1,2,3",
         "--paper-cases", "none", "--controllers", "tpv_sym,reference", "--workers", "2"]


def _journal(path):
    lines = path.read_text().splitlines()
    assert "settings" in json.loads(lines[0])
    rows = [json.loads(ln) for ln in lines[1:]]
    keys = [tuple(r[k] for k in ff.KEY) for r in rows]
    assert len(keys) == len(set(keys)), "a flight twice in the journal"
    return dict(zip(keys, rows))


def _alive(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            return "\nState:\tZ" not in f.read()
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc and PR_SET_PDEATHSIG")
@pytest.mark.parametrize("sig, code", [(15, 143), (9, -9)])
def test_killed_mid_run_then_resumed_keeps_every_flight_once(tmp_path, sig, code):
    """SIGTERM or SIGKILL to a run of 36 (fake, 0.25 s) flights on 2 workers once some are journaled:
    SIGTERM exits 143 with one line; after either, no worker is left flying (before: SIGTERM killed the
    parent alone, and its spawned workers flew on), the journal parses with each flight once, and
    --resume flies exactly the rest, keeping the journaled rows unchanged."""
    pids = tmp_path / "pids"
    pids.mkdir()
    driver = tmp_path / "driver.py"
    driver.write_text(_DRIVER.format(examples=str(ROOT / "examples"), pids=str(pids)))
    out = tmp_path / "out"
    cmd = [sys.executable, str(driver), *_ARGS, "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    journal = out / ff.Journal.NAME
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120:
        if journal.exists() and len(journal.read_text().splitlines()) >= 1 + 4:
            break
        time.sleep(0.05)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    if sig == 15:
        assert err.strip().splitlines()[-1].startswith("flight_family: interrupted; ") and "--resume" in err
    time.sleep(2.0)
    assert not [pid for pid in os.listdir(pids) if _alive(int(pid))], "a worker outlived the run"
    before = _journal(journal)
    assert 4 <= len(before) < 36
    r = subprocess.run(cmd + ["--resume"], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    after = _journal(journal)
    todo = {j for j in ff.jobs(["rotorpy"], ["hover", "circle", "wind"], [1, 2, 3], ["crazyflie", "hummingbird"], [],
                               [1]) if j[4] in ("tpv_sym", "reference")}
    assert set(after) == todo and len(todo) == 36
    assert all(after[k] == v for k, v in before.items())
    flown = [ln for ln in r.stdout.splitlines() if ln.startswith("[") and "/" in ln.split()[0]]
    assert len(flown) == 36 - len(before)                  # one progress line per flight flown on resume


# ---- the first unhealthy step of a flight, and the reference rows' digest ----------------------------------------
def test_the_first_unhealthy_step_is_recorded_with_its_code_and_time():
    t = np.arange(0, 1, 0.01)
    h = np.zeros(len(t), int)
    assert ff.first_unhealthy(t, h) == {"first_unhealthy": "none", "first_unhealthy_code": 0, "first_unhealthy_t": None}
    h[24:30], h[60] = 3, 4                         # theta_hat_zero from 0.24 s, recovered; F_saturation later
    assert ff.first_unhealthy(t, h) == {"first_unhealthy": "theta_hat_zero", "first_unhealthy_code": 3,
                                        "first_unhealthy_t": pytest.approx(0.24)}
    h[5] = 7
    assert ff.first_unhealthy(t, h)["first_unhealthy"] == "bad_par"     # the Controller's own codes too
    assert ff.first_unhealthy(t, None)["first_unhealthy"] == ff.NOT_APPLICABLE
    assert {"first_unhealthy", "first_unhealthy_code", "first_unhealthy_t"} <= set(ff.METRICS)


def test_an_ok_flight_through_an_unhealthy_step_is_named_in_the_table_csv_and_summary(tmp_path):
    """The status judges a flight's end: the paper's law on the Hummingbird's mismatch passed
    theta_hat_zero at 0.24 s and counted "ok" with nothing saying so.  Its first unhealthy step is a
    column of the csv and the table, and the summary names the flights that recovered; a row of an
    older journal says "unknown" (or its "health", the same first step to 0.01 s), and --resume does
    not fly it again for that."""
    rows = _family([1, 1], [2, 2])
    rows[0].update(first_unhealthy="none", first_unhealthy_code=0, first_unhealthy_t=None)
    rows[2].update(first_unhealthy="theta_hat_zero", first_unhealthy_code=3, first_unhealthy_t=0.2449)
    rows.append(_row(seed=0, ctl="paper", err=0.003))
    rows[-1]["health"] = "F_saturation at t = 0.33 s"             # an older row: flight_metrics' health only
    p = ff.pair(rows)
    assert [(r["tpv_first_unhealthy"], r["tpv_first_unhealthy_t"]) for r in p] == [("none", None),
                                                                                 ("theta_hat_zero", 0.2449)]
    assert p[0]["paper_first_unhealthy"] == "F_saturation" and p[0]["paper_first_unhealthy_t"] == 0.33
    assert p[1]["paper_first_unhealthy"] is None and {r["ref_first_unhealthy"] for r in p} == {ff.NOT_APPLICABLE}
    cell = [ln for ln in ff.markdown(p).splitlines() if "| hover |" in ln][0]
    assert cell.endswith("| seed 0: none, seed 1: theta_hat_zero at 0.24 s; paper's law: F_saturation at 0.33 s |")
    crit = ff.criteria(p)
    assert crit[0][1] and "ok at the end after an unhealthy step (recovered) on 1 (crazyflie hover seed 1: " \
        "theta_hat_zero at 0.24 s)" in crit[0][2]
    assert "paper's law ok at the end after an unhealthy step on 1 (crazyflie hover seed 0: F_saturation at 0.33 s)" \
        in crit[-1][2]
    del rows[0]["first_unhealthy"]                                  # an older row that does not say
    assert ff.unhealthy_event(rows[0]) == (ff.UNKNOWN, None)
    assert ff.unhealthy_event({**rows[0], "health": "ok"}) == ("none", None)
    assert ff.unhealthy_event({**rows[0], "health": "garbage at t = x s"}) == (ff.UNKNOWN, None)
    assert "first unhealthy step not recorded on 1" in ff.criteria(ff.pair(rows))[0][2]
    ff.write_outputs(tmp_path, rows)
    import csv
    with open(tmp_path / "flight_family.csv") as f:
        got = list(csv.DictReader(f))
    assert [r["tpv_first_unhealthy"] for r in got] == ["unknown", "theta_hat_zero"]
    assert got[1]["tpv_first_unhealthy_t"] == "0.245" and got[0]["ref_first_unhealthy"] == "n/a"
    j = ff.Journal(tmp_path, {"t_final": 10.0}, resume=False)        # --resume keeps rows without the field
    for r in rows:
        j.add(r)
    assert ff.main(["--out", str(tmp_path), "--sims", "rotorpy", "--vehicles", "crazyflie", "--cases", "hover",
                    "--seeds", "0,1", "--paper-cases", "hover", "--resume", "--dry-run"]) == 0


def test_the_ablation_table_lists_the_flights_through_an_unhealthy_step():
    import variant_ablation as va
    rows = [_row(case="heavy", ctl="paper", seed=1), _row(case="heavy", ctl="full", seed=1), _row(case="heavy", seed=2)]
    rows[0].update(first_unhealthy="theta_hat_zero", first_unhealthy_t=0.24)
    rows[1].update(first_unhealthy="none")
    text = va.markdown(rows, ["full", "paper"], {})
    assert "passed through an unhealthy step (the first one; the status judges the end): 1 of 3 (not recorded on 1):" \
        in text and "- heavy crazyflie seed 1 paper (ok): theta_hat_zero at 0.24 s" in text


def test_reference_rows_carry_a_digest_of_the_path_and_controller_they_flew(tmp_path, monkeypatch):
    """The reference controllers fly the circle cases at a fraction of tpv_sym's envelope, but their
    rows had no digest, so --resume kept them when the envelope changed.  Now their params_sha is
    of reference_inputs: a circle row's changes with the envelope and the beyond factor, a hover
    row's does not; --resume flies again a reference row whose digest is not today's and keeps one
    without a digest (older journals)."""
    pytest.importorskip("rotorpy")
    monkeypatch.setattr(ff, "fly_rotorpy", lambda *args: ({}, "ok", 1.0))
    job = ("rotorpy", "crazyflie", "circle", 1, "reference")
    row = ff.run_job(job, 1.0)
    sha = {c: ff.params_sha("rotorpy", "crazyflie", c, "reference") for c in ("hover", "circle", "beyond")}
    assert row["params_sha"] == sha["circle"] and len(set(sha.values())) == 3
    assert ff.params_sha("rotorpy", "crazyflie", "beyond", "reference", beyond=2.0) != sha["beyond"]
    assert ff.params_sha("rotorpy", "crazyflie", "circle", "reference", beyond=2.0) == sha["circle"]
    assert ff.reference_inputs("rotorpy", "crazyflie", "circle")["controller"]["name"] == "SE3Control"
    settings = {"t_final": 1.0, "beyond_factor": 1.5, "time_scaling": "auto"}

    def stale(rows):
        lines = [{"settings": settings}] + rows
        (tmp_path / "flight_family.jsonl").write_text("\n".join(json.dumps(r) for r in lines) + "\n")
        return ff.stale_flights(ff.Journal(tmp_path, settings, resume=True))
    hover = {**row, "case": "hover", "params_sha": sha["hover"]}
    assert stale([row, hover]) == []
    old = {k: v for k, v in row.items() if k != "params_sha"} | {"seed": 2}
    assert stale([old]) == []                                        # no digest: kept, as before
    from tpv_sym.integrations import rotorpy
    env = rotorpy.envelope
    monkeypatch.setattr(rotorpy, "envelope", lambda p: 0.9 * env(p))      # a rule that derives another envelope
    assert stale([row, hover, old]) == [job]                        # the envelope changed: the circle again


def test_reference_rows_without_a_digest_on_another_envelope_are_kept_with_a_note(tmp_path, capsys):
    """A reference row of an older journal (no digest) on a circle case records the envelope that
    timed its path: --resume keeps it (as before), and says so when today's envelope differs."""
    pytest.importorskip("rotorpy")
    from tpv_sym.integrations.rotorpy import envelope
    today = envelope(ff.vehicle_path("rotorpy", "crazyflie", "circle"))
    argv = ["--sims", "rotorpy", "--vehicles", "crazyflie", "--cases", "circle,hover", "--seeds", "1", "--controllers",
            "reference", "--out", str(tmp_path), "--resume", "--dry-run"]
    for env, noted in ((today, False), (0.5 * today, True)):
        rows = [{"settings": {"t_final": 10.0}}, _row(case="circle", ctl="reference") | {"envelope": env},
                _row(case="hover", ctl="reference") | {"envelope": 0.5 * today}]
        (tmp_path / ff.Journal.NAME).write_text("\n".join(json.dumps(r) for r in rows) + "\n")
        assert ff.main(argv) == 0
        out, err = capsys.readouterr()
        assert out.splitlines()[-1] == "0 flights to fly (2 of 2 already in the journal)"
        assert (err == "flight_family: --resume: note: 1 flights without a digest (an older journal) flew a circle "
                f"timed by another envelope than today's (first: rotorpy crazyflie circle 1 reference, {0.5 * today:.6g} "
                f"m/s^2, today {today:.6g}); they are kept: delete their lines to fly them again\n") if noted else err == ""
