"""What each departure of the vehicle path costs and buys: Params.for_vehicle's defaults turned off one at a time.

    nice python examples/variant_ablation.py [--out out/ablation] [--workers 1] [--sims rotorpy]
        [--cases noise,heavy,wind] [--vehicles crazyflie,...] [--seeds 1,2] [--variants all|NAME,...]
        [--t-final 10] [--timeout S] [--resume] [--dry-run] [--table]

On examples/flight_family.py's flights and draws (its flight functions: the same vehicles, paths,
offsets, headings, winds, noise and mismatch), tpv_sym's Controller flies each case as

  full         the vehicle path: the integrations' vehicle_params (Params.for_vehicle) as a user calls them
  paper        the paper's law: the same parameters with every variant of tpv_sym.params.variants at 0
               (flight_family.py's paper row: the drag extension's fields among them)
  NAME         the vehicle path with one departure turned off (ABLATIONS below: a for_vehicle switch,
               or variant fields set to 0, which is the paper's term; integral_gate: the integral action
               ungated, for_vehicle's integral_gate=False rule; mu1_dead_zone: for_vehicle's rule that
               drops the dead-zone of (37) under noise turned off, mu1_dead_zone=True; drag: the drag
               extension's fields at 0, RotorPy's vehicle_params(drag=False))

The paper's law keeps for_vehicle's derivation rules (the lag margin, the pole rules, the yaw rule
under noise: they choose gains, not terms of the law), so the gap between ``full`` and ``paper`` is
the variants' alone; the rules are ablated against ``full`` like the variants.  Where a departure
changes nothing in a case's parameters (the dead-zones without noise, the yaw rule on a vehicle
whose yaw noise torque is within its budget, the drag extension on crazyflow and the PX4 vehicle,
which have no rotor drag, ...), the flight would be ``full``'s to the last bit:
it is not flown, and its cell says "= full".

Writes, under --out: variant_ablation.jsonl (the journal: the settings on its first line, one
flight a line, rewritten atomically after each flight, with a digest of the parameters it flew;
--resume keeps its flights, flies again those that did not finish (timeout, error) and those today's
code would fly with other parameters, and refuses such a flight outside the run's selection, so that
the table holds one law, and a journal holding a flight twice) and
variant_ablation.md (RMS position error after the transient per case, vehicle and seed, and per
departure over the flights: on how many turning it off was better or worse than ``full`` by more
than 10 %, the median ratio; the flights that passed through an unhealthy step with the first one,
row field "first_unhealthy"; --table writes it again from the journal, flying nothing).  Exit status 0 (failed flights are rows), 2 for bad options (one
line), 130/143/129 when interrupted (the flights flown are kept).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import flight_family as ff  # noqa: E402  (its flights, draws, workers and journal)

# name -> (for_vehicle switches, Params fields, what is turned off)
ABLATIONS = {
    "integral_action": ({"integral_action": False}, {}, "the integral action b_hat (lambda_b, b_hat_bound)"),
    "integral_gate": ({"integral_gate": False}, {}, "the integral action's gate (b_hat_gate; off: ungated, pole k1/5)"),
    "kappa_leaks": ({"kappa_floor": None}, {}, "the kappa leaks (kappa1_leak, kappa2_leak)"),
    "estimate_bounds": ({"estimate_bounds": False}, {}, "the projections of mu1_hat, vartheta1_hat, vartheta2_hat"),
    "theta_clip": ({"theta_clip": False}, {}, "the sampled clip of theta_bar_hat (38)"),
    "dead_zones": ({}, {"s2_dead_zone": 0.0, "Omega_dead_zone": 0.0}, "the dead-zones of (46)-(47), and of (37) where "
                   "for_vehicle keeps it (noise)"),
    "mu1_dead_zone": ({"mu1_dead_zone": True}, {}, "the rule dropping (37)'s dead-zone under noise where mu1_hat is "
                      "projected (on: the dead-zone kept)"),
    "drag": ({}, {"drag_ned_xy": 0.0, "drag_ned_z": 0.0}, "the drag extension (drag_ned_xy, drag_ned_z: RotorPy's "
             "vehicle_params(drag=False))"),
    "lag_margin": ({"lag_uncertainty": 1.0}, {}, "the rotor-lag margin L = 1.5 (L = 1)"),
    "pole_lag_margin": ({"pole_lag_margin": False}, {}, "theta_hat's pole rule judging L tau under noise"),
    "yaw_rule": ({"max_yaw_moment": None}, {}, "the yaw rule under noise (yaw-axis gains)"),
}
NOISE_SWITCHES = ("mu1_dead_zone",)     # for_vehicle switches of a rule of noise= (refused without it)
BASES = ("full", "paper")
NAMES = BASES + tuple(ABLATIONS)
CASES = ("noise", "heavy", "wind")
SEEDS = (1, 2)
WORSE = 1.1                  # "worse" / "better": off / full error ratio beyond 1.1 (or below 1/1.1)


class Journal(ff.Journal):
    NAME = "variant_ablation.jsonl"


def variant(name, case=None):
    """flight_family.controller_params' (switches, fields) for ``name`` in ``case``; None for the two
    bases.  A switch of NOISE_SWITCHES is left out of a case without noise (for_vehicle refuses it
    there: the rule it turns off acts only under noise=), so that the flight is ``full``'s."""
    if name in BASES:
        return None
    switches, fields = ABLATIONS[name][:2]
    if case != "noise":
        switches = {k: v for k, v in switches.items() if k not in NOISE_SWITCHES}
    return switches, fields


def flights(sims, cases, vehicles, seeds, names):
    """(sim, vehicle, case, seed, name) of every flight, seed by seed (a run cut short misses seeds)."""
    return [(sim, v, c, int(seed), n) for seed in seeds for sim in ff.SIMS if sim in sims
            for v in ff.VEHICLES[sim] if not vehicles or v in vehicles for c in cases for n in names]


def params_of(sim, vehicle, case, name, base=None):
    """The Params the Controller of flight (sim, vehicle, case, *, name) flies."""
    return ff.controller_params(sim, vehicle, case, "paper" if name == "paper" else "tpv_sym", variant(name, case),
                                base)


fingerprint = ff.fingerprint          # the digest of a flight's Params (its row's "params_sha")


def sha_of(job):
    """Today's fingerprint of an ablation flight's Params (None for a name this code has not)."""
    sim, v, case, _, name = job
    return fingerprint(params_of(sim, v, case, name)) if name in NAMES else None


def same_as(sim, vehicle, case, names) -> dict:
    """name -> the earlier name (full first) whose Controller parameters are equal (the flight
    would be the same to the last bit), or to itself."""
    seen, out = [], {}
    base = ff.vehicle_path(sim, vehicle, case)
    for n in names:
        p = params_of(sim, vehicle, case, n, base)
        out[n] = next((m for m, q in seen if q == p), n)
        seen.append((n, p))
    return out


def run_flight(job, t_final):
    """One flight of the ablation (flight_family.run_job with the variant's parameters)."""
    sim, v, case, seed, name = job
    row = ff.run_job((sim, v, case, seed, "paper" if name == "paper" else "tpv_sym"), t_final, variant=variant(name, case))
    row["controller"] = name                # run_job's params_sha is of the variant's parameters (params_of)
    return row




# ---------------------------------------------------------------- the table

def _err(r):
    return 1e3 * ff._num(r.get("rms_error_late")) if r and r.get("status") == "ok" else float("nan")


def _cell(r):
    if r is None:
        return "·"
    st = ff._short(r.get("status"))
    return ff._fmt(_err(r)) if st == "ok" else st


def _ratio(r, full):
    """off/full error ratio of one flight: inf where only full flew ok, 0 where only r did, None where neither."""
    x, y = _err(r), _err(full)
    if math.isfinite(x) and math.isfinite(y):
        return x / y if y > 0 else None
    if r is None or full is None or not (math.isfinite(x) or math.isfinite(y)):
        return None
    return 0.0 if math.isfinite(x) else math.inf


def _median(x):
    x = sorted(x)
    m = x[len(x) // 2] if len(x) % 2 else (x[len(x) // 2 - 1] + x[len(x) // 2]) / 2
    return "∞" if m == math.inf else ff._fmt(m)


def markdown(rows, names, aliases) -> str:
    """The errors (mm, RMS t >= t_final/2; seed by seed in a cell) per case and vehicle, and per
    departure how turning it off compares with full over the flights of both (one that is not ok
    counts against it)."""
    by = {}
    for r in rows:
        by.setdefault(tuple(r[k] for k in ff.KEY[:3]), {}).setdefault(r["seed"], {})[r["controller"]] = r
    cols = list(BASES) + [n for n in names if n not in BASES]
    head = ["case", "vehicle", "seeds"] + [n if n in BASES else f"− {n}" for n in cols]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    ratios = {n: [] for n in cols if n != "full"}
    case_order = list(CASES) + [c for c in ff.CASES if c not in CASES]
    order = {c: i for i, c in enumerate(case_order)}
    for key in sorted(by, key=lambda k: (order.get(k[2], 99), k[0], k[1])):
        sim, v, case = key
        seeds, al = sorted(by[key]), aliases.get(key, {})
        cells = []
        for n in cols:
            src = al.get(n, n)
            got = [by[key][s].get(src) for s in seeds]
            cells.append(f"= {src}" if src != n and any(got) else " / ".join(_cell(r) for r in got))
            if n != "full":
                ratios[n] += [(case, q) for q in (_ratio(r, by[key][s].get("full")) for r, s in zip(got, seeds))
                              if q is not None]
        lines.append("| " + " | ".join([case, v if sim == "rotorpy" else f"{v} ({sim})", ",".join(map(str, seeds))]
                                       + cells) + " |")
    present = [c for c in case_order if any(k[2] == c for k in by)]
    lines += ["", "Turned off (or the paper's law) against full, per case: flights better by more than "
              f"{WORSE - 1:.0%} / within / worse (a flight not ok counts as worse), median error ratio off/full "
              "(1: unchanged; the same parameters count as 1):", "",
              "| departure | " + " | ".join(present) + " |", "|---|" + "---|" * len(present)]
    for n, rs in ratios.items():
        cells = []
        for c in present:
            x = [q for cc, q in rs if cc == c]
            b, w = sum(q < 1 / WORSE for q in x), sum(q > WORSE for q in x)
            cells.append(f"{b} / {len(x) - b - w} / {w}, {_median(x)}" if x else "-")
        lines.append(f"| {'paper (all variants off)' if n == 'paper' else '− ' + n} | " + " | ".join(cells) + " |")
    return "\n".join(lines + [""] + unhealthy_lines(rows)) + "\n"


def unhealthy_lines(rows) -> list:
    """The flights that passed through an unhealthy step (a status judges the end, so an "ok"
    flight may have): each with its first one (flight_family.unhealthy_event), and how many rows
    do not say (older journals, flights that did not finish)."""
    ev = [(r, *ff.unhealthy_event(r)) for r in rows]
    hit = [(r, n, t) for r, n, t in ev if n not in ("none", ff.UNKNOWN, ff.NOT_APPLICABLE)]
    unknown = sum(n == ff.UNKNOWN for _, n, _ in ev)
    out = [f"Flights that passed through an unhealthy step (the first one; the status judges the end): {len(hit)} "
           f"of {len(rows)}" + (f" (not recorded on {unknown})" if unknown else "") + (":" if hit else ".")]
    out += [f"- {r['case']} {r['vehicle']} seed {r['seed']} {r['controller']} ({ff._short(r.get('status'))}): "
            f"{ff._event(n, t)}" for r, n, t in hit]
    return out


# ---------------------------------------------------------------- the command line

def _fail(text):
    print(f"variant_ablation: {text}", file=sys.stderr)
    raise SystemExit(2)


def _items(text, allowed, option):
    items = [x.strip() for x in text.split(",") if x.strip()]
    bad = [x for x in items if x not in allowed]
    if bad or not items:
        _fail(f"{option}: {', '.join(bad) or 'empty'} not among {', '.join(allowed)}")
    if len(set(items)) != len(items):
        _fail(f"{option}: {text!r} names one twice")
    return items


def parse(argv=None):
    """The options, checked: a bad one is one line on stderr and exit status 2."""
    class Parser(argparse.ArgumentParser):
        def error(self, message):
            _fail(message)

    ap = Parser(description=__doc__.splitlines()[0], allow_abbrev=False)
    ap.add_argument("--out", default="out/ablation")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--sims", default="rotorpy")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--vehicles", default=None, help="a subset of the vehicle files (default: all)")
    ap.add_argument("--seeds", default=",".join(map(str, SEEDS)))
    ap.add_argument("--variants", default="all", help="the departures turned off: all, or names of "
                    + ", ".join(ABLATIONS) + " (full and the paper's law always fly)")
    ap.add_argument("--t-final", type=float, default=10.0)
    ap.add_argument("--timeout", type=float, default=None, help="s per flight (default 60 t_final)")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--dry-run", action="store_true", help="print the flights that would be flown, fly none")
    ap.add_argument("--table", action="store_true", help="write the table of OUT's journal again, fly none")
    a = ap.parse_args(argv)
    a.sims = _items(a.sims, ff.SIMS, "--sims")
    a.cases = _items(a.cases, ff.CASES, "--cases")
    a.vehicles = None if a.vehicles is None else _items(a.vehicles, ff.ROTORPY_VEHICLES + ff.CRAZYFLOW_DRONES, "--vehicles")
    a.variants = list(ABLATIONS) if a.variants == "all" else _items(a.variants, tuple(ABLATIONS), "--variants")
    try:
        a.seeds = [int(s) for s in a.seeds.split(",")]
    except ValueError:
        _fail(f"--seeds: {a.seeds!r} is not a comma-separated list of integers")
    if len(set(a.seeds)) != len(a.seeds) or any(s < 0 for s in a.seeds):
        _fail(f"--seeds: {a.seeds} must be distinct integers >= 0")
    for name, ok in (("--workers", a.workers >= 1),
                     ("--t-final", math.isfinite(a.t_final) and 0 < a.t_final <= ff.MAX_T_FINAL),
                     ("--timeout", a.timeout is None or (math.isfinite(a.timeout) and a.timeout > 0))):
        if not ok:
            _fail(f"{name}: {getattr(a, name[2:].replace('-', '_'))} is out of range")
    a.timeout = 60.0 * a.t_final if a.timeout is None else a.timeout
    return a


def main(argv=None) -> int:
    a = parse(argv)
    from tpv_sym import interrupt
    from tpv_sym.errors import ParameterError
    from tpv_sym.files import atomic_write, check_output_dir
    interrupt.install()
    names = list(BASES) + a.variants
    try:
        out = Path(a.out) if a.dry_run or a.table else check_output_dir(a.out, "--out", files=(Journal.NAME,
                                                                                             "variant_ablation.md"))
        journal = Journal(out, {"t_final": a.t_final}, a.resume or a.table)
    except ParameterError as e:
        _fail(str(e))
    if a.table and not journal.rows:
        _fail(f"--table: {str(journal.path)!r} holds no flight")
    todo = [] if a.table else flights(a.sims, a.cases, a.vehicles, a.seeds, names)
    # the table's columns and cases: this run's and the journal's (--resume with other --variants or --cases)
    names = [n for n in NAMES if (n in names and not a.table) or any(r["controller"] == n for r in journal.rows.values())]
    keys = dict.fromkeys([j[:3] for j in todo] + [tuple(r[k] for k in ff.KEY[:3]) for r in journal.rows.values()])
    aliases = {k: same_as(*k, names) for k in keys}
    if not a.table:
        try:                  # flights of another law are flown again (flight_family.drop_stale)
            ff.drop_stale(journal, todo, "variant_ablation", sha_of)
            ff.retry_unfinished(journal, todo, "variant_ablation")
        except ParameterError as e:
            _fail(str(e))
    rest = [j for j in todo if aliases[j[:3]][j[4]] == j[4] and not journal.done(j)]
    if a.dry_run:
        for j in rest:
            print(" ".join(map(str, j)))
        print(f"{len(rest)} flights to fly ({sum(aliases[j[:3]][j[4]] != j[4] for j in todo)} of {len(todo)} "
              "with the parameters of an earlier one, not flown)")
        return 0
    journal.write()

    def write():
        text = markdown(list(journal.rows.values()), names, aliases)
        atomic_write(out / "variant_ablation.md", text)
        return text

    t0, n = time.monotonic(), len(rest)

    def on_row(row):
        journal.add(row)
        write()
        k = n - sum(1 for j in rest if not journal.done(j))
        print(f"[{k}/{n} {time.monotonic() - t0:.0f} s] {' '.join(str(row[x]) for x in ff.KEY)}: {row['status']} "
              f"{_cell(row)} mm ({row.get('wall_s', 0):.0f} s)", flush=True)

    from tpv_sym.studies.batch import cap_workers
    workers, note = cap_workers(a.workers, max(1, n))
    if note:
        print(f"variant_ablation: {note}", file=sys.stderr)
    try:
        ff.run_jobs(rest, a.t_final, workers, a.timeout, on_row, flight=run_flight)
    except KeyboardInterrupt as e:
        journal.write()
        print(f"variant_ablation: interrupted; {len(journal.rows)} flights kept in {journal.path} (--resume)",
              file=sys.stderr)
        return 128 + getattr(e, "signum", 2)
    print(write())
    return 0


if __name__ == "__main__":
    sys.exit(main())
