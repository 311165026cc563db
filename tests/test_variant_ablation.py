"""examples/variant_ablation.py without flying: its departures are for_vehicle's switches and
variant fields, its flights, its table, and its bad options (one line, exit status 2)."""
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

from tpv_sym.params import vehicles
from tpv_sym.params.variants import VARIANTS

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))
import variant_ablation as va  # noqa: E402


def test_every_departure_is_a_for_vehicle_switch_or_variant_fields_and_names_what_it_turns_off():
    keywords = inspect.signature(vehicles.derive).parameters
    for name, (switches, fields, what) in va.ABLATIONS.items():
        assert bool(switches) != bool(fields), name               # one mechanism each
        assert all(k in keywords for k in switches), name
        assert all(f in VARIANTS and v == 0 for f, v in fields.items()), name     # 0: the paper's term
        assert what
    assert set(va.NAMES) == set(va.BASES) | set(va.ABLATIONS) and len(va.NAMES) == len(set(va.NAMES))
    assert va.variant("full") is None and va.variant("paper") is None
    assert va.variant("integral_action") == ({"integral_action": False}, {})


def test_flights_are_seed_by_seed_with_every_name():
    todo = va.flights(["rotorpy"], ["noise", "wind"], ["hummingbird"], [2, 1], ["full", "paper", "theta_clip"])
    assert len(todo) == len(set(todo)) == 2 * 2 * 3
    assert [j[3] for j in todo] == [2] * 6 + [1] * 6
    assert todo[0] == ("rotorpy", "hummingbird", "noise", 2, "full")


def test_table_marks_the_same_parameters_and_counts_better_and_worse():
    def row(v, seed, name, err, status="ok"):
        return {"sim": "rotorpy", "vehicle": v, "case": "noise", "seed": seed, "controller": name, "status": status,
                "rms_error_late": err}
    rows = [row("crazyflie", 1, "full", 0.010), row("crazyflie", 1, "paper", 0.005),
            row("crazyflie", 1, "integral_action", 0.006), row("crazyflie", 1, "theta_clip", 0.02, "fly-away")]
    aliases = {("rotorpy", "crazyflie", "noise"): {"full": "full", "paper": "paper", "integral_action":
                                                   "integral_action", "theta_clip": "theta_clip", "yaw_rule": "full"}}
    rows += [row("crazyflie", 2, "full", 0.004), row("crazyflie", 2, "theta_clip", 0.004)]
    text = va.markdown(rows, ["full", "paper", "integral_action", "theta_clip", "yaw_rule"], aliases)
    assert "| noise | crazyflie | 1,2 | 10 / 4 | 5 / · | 6 / · | fly-away / 4 | = full |" in text
    assert "| − integral_action | 1 / 0 / 0, 0.6 |" in text and "| − yaw_rule | 0 / 2 / 0, 1 |" in text
    assert "| − theta_clip | 0 / 1 / 1, ∞ |" in text             # not ok where full flew: counted as worse


@pytest.mark.parametrize("args, says", [
    (["--variants", "integral_action,nope"], "--variants: nope not among integral_action"),
    (["--variants", "theta_clip,theta_clip"], "--variants: 'theta_clip,theta_clip' names one twice"),
    (["--cases", ""], "--cases: empty not among"),
    (["--vehicles", ""], "--vehicles: empty not among"),            # not 'every vehicle'
    (["--table", "--out", "/nonexistent/ablation"], "--table: '/nonexistent/ablation/variant_ablation.jsonl' holds no flight"),
    (["--seeds", "1,x"], "--seeds: '1,x' is not a comma-separated list of integers"),
    (["--workers", "0"], "--workers: 0 is out of range"),
    (["--t-final", "nan"], "--t-final: nan is out of range"),
    (["--colour"], "unrecognized arguments: --colour"),
])
def test_bad_options_are_one_line_and_exit_2(args, says):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "variant_ablation.py"), *args],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("variant_ablation: ") and says in lines[0], r.stderr


def test_a_departure_that_changes_no_parameter_is_not_flown_but_named_after_the_flight_it_equals():
    pytest.importorskip("rotorpy")
    names = list(va.NAMES)
    noise = va.same_as("rotorpy", "hummingbird", "noise", names)
    # the Hummingbird's omega_att is set by its sample rate, so the lag margin and the pole rule that judges
    # it change nothing; its yaw rule acts under noise (the Crazyflie's yaw noise torque is within budget)
    assert noise["lag_margin"] == noise["pole_lag_margin"] == "full"
    assert all(noise[n] == n for n in ("paper", "integral_action", "integral_gate", "kappa_leaks", "estimate_bounds",
                                       "theta_clip", "dead_zones", "yaw_rule"))
    assert va.same_as("rotorpy", "crazyflie", "noise", names)["yaw_rule"] == "full"
    still = va.same_as("rotorpy", "crazyflie", "wind", names)          # no noise: no dead-zones, no noise rules
    assert still["dead_zones"] == still["pole_lag_margin"] == still["yaw_rule"] == "full"
    assert still["lag_margin"] == "lag_margin"
    off = va.ff.controller_params("rotorpy", "crazyflie", "wind", "tpv_sym", va.variant("integral_action"))
    assert off.lambda_b == 0 and off.kappa1_leak > 0 and off.theta_clip == 1      # only that one off
    full = va.ff.controller_params("rotorpy", "crazyflie", "wind", "tpv_sym")
    ungated = va.ff.controller_params("rotorpy", "crazyflie", "wind", "tpv_sym", va.variant("integral_gate"))
    assert full.b_hat_gate > 0 and ungated.b_hat_gate == 0                          # the ungated rule ...
    assert ungated.lambda_b == pytest.approx(full.lambda_b * vehicles.B_RATE_DIVISOR_GATED / vehicles.B_RATE_DIVISOR)
