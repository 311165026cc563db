"""The table "Choosing gains" of tpv_sym/studies/README.md from held-out montecarlo folders.

    python examples/choosing_gains.py NAME=FOLDER[,FOLDER...] ... [--figure PATH]

Each NAME is a parameter set (a preset name), each FOLDER a montecarlo output (runs.csv,
summary.json) of that set on held-out draws; several folders of one set (disjoint seed
blocks of the same distribution, e.g. a validation run split over two processes, or one
stopped early) are merged by seed.  Prints, per set and distribution, the converged
fraction with its 95 % Wilson interval, t_conv median and q95, peak thrust and peak
||Gamma|| over the converged runs, and the failures by reason, using tpv_sym.studies.tune's
own metrics.  ``--figure`` writes the region-of-attraction comparison of the first
distribution's folders (plots.write_roa_comparison).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from tpv_sym import Params
from tpv_sym.files import atomic_write
from tpv_sym.studies.batch import read_runs
from tpv_sym.studies.tune import metrics, wilson


def load(folders):
    rows, seen, info = [], set(), []
    for f in folders:
        s = json.loads((Path(f) / "summary.json").read_text())
        info.append((s["study"], s["params"], s.get("interrupted", False)))
        for r in read_runs(Path(f) / "runs.csv"):
            if r["seed"] in seen:
                continue
            seen.add(r["seed"])
            for k in ("t_conv", "max_T", "max_Gamma", "max_F_over_Um", "min_kappa1"):
                r[k] = float(r[k]) if r.get(k) not in ("", None) else (None if k == "t_conv" else math.nan)
            rows.append(r)
    studies = {(i[0]["p0_box"], i[0]["v0_box"], i[0]["t_final"]) for i in info}
    # summaries written before a parameter was added lack it: compare the keys all have, and
    # require the others to hold their default value
    common = set.intersection(*(set(i[1]) for i in info))
    default = Params().to_dict()
    params = {json.dumps({k: i[1][k] for k in sorted(common)}) for i in info}
    extra_ok = all(i[1][k] == default.get(k) for i in info for k in set(i[1]) - common)
    if len(studies) != 1 or len(params) != 1 or not extra_ok:
        sys.exit(f"choosing_gains: the folders {folders} are not one parameter set on one distribution")
    st = info[0][0]
    return rows, st, Params.from_dict({k: info[0][1][k] for k in common}), any(i[2] for i in info)


def summarize(rows, study):
    m = metrics(rows, study["t_final"])
    conv = [r for r in rows if r["status"] == "converged"]
    m["peak_T_converged"] = max((r["max_T"] for r in conv), default=math.nan)
    m["peak_Gamma_converged"] = max((r["max_Gamma"] for r in conv), default=math.nan)
    m["ci95"] = list(wilson(m["converged"], m["n_draws"]))
    seeds = sorted(int(r["seed"]) for r in rows)
    m["seeds"] = [seeds[0], seeds[-1] + 1] if seeds else [0, 0]
    m["unexplained_failures"] = sum(1 for r in rows if r["status"] != "converged" and not r["reason"])
    m["min_kappa1"] = min((r["min_kappa1"] for r in rows if not math.isnan(r["min_kappa1"])), default=None)
    return m


def row(name, dist, m):
    lo, hi = m["ci95"]
    fails = ", ".join(f"{k} {n}" for k, n in sorted(m["failures"].items())) or "none"
    if not m["converged"]:
        return f"| {name} | {dist} | 0/{m['n_draws']} [0.0, {100 * hi:.1f}] | – | – | – | – | {fails} |"
    return (f"| {name} | {dist} | {m['converged']}/{m['n_draws']} = {100 * m['converged_fraction']:.1f} % "
            f"[{100 * lo:.1f}, {100 * hi:.1f}] | {m['t_conv_q50']:.2f} s | {m['t_conv_q95']:.2f} s "
            f"| {m['peak_T_converged']:.3g} N | {m['peak_Gamma_converged']:.3g} N m | {fails} |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sets", nargs="+", metavar="NAME=FOLDER[,FOLDER...]")
    ap.add_argument("--figure", default=None, help="region-of-attraction comparison of the given folders")
    ap.add_argument("--json", default=None, help="also write the merged figures as JSON")
    ap.add_argument("--figure-same-seeds", action="store_true",
                    help="the figure shows only the seeds every set has (the same draws side by side)")
    args = ap.parse_args(argv)
    print("| preset | distribution | converged [95 % Wilson CI] | t_conv median | t_conv q95 | peak T | peak ‖Γ‖ "
          "| failures by reason |\n|---|---|---|---|---|---|---|---|")
    out, fig = {}, []
    for spec in args.sets:
        name, _, folders = spec.partition("=")
        rows, st, P, interrupted = load(folders.split(","))
        dist = "Section 5" if st["p0_box"] == 10 and st["v0_box"] == 2 else f"p0 ±{st['p0_box']:g}, v0 ±{st['v0_box']:g}"
        m = summarize(rows, st)
        out[spec] = m
        print(row(name, dist, m))
        fig.append((folders.split(","), name, P, rows))
    if args.json:
        atomic_write(args.json, json.dumps(out, indent=2) + "\n")
    if args.figure:
        import csv
        import tempfile

        from tpv_sym.studies.batch import ROW_FIELDS
        from tpv_sym.plots import write_roa_comparison
        if args.figure_same_seeds:
            common = set.intersection(*({r["seed"] for r in f[3]} for f in fig))
            fig = [(f[0], f[1], f[2], [r for r in f[3] if r["seed"] in common]) for f in fig]
        with tempfile.TemporaryDirectory() as tmp:
            paths = []
            for i, (_, name, P, rows) in enumerate(fig):
                p = Path(tmp) / f"{i}.csv"
                with open(p, "w", newline="") as fh:
                    w = csv.DictWriter(fh, fieldnames=ROW_FIELDS, extrasaction="ignore")
                    w.writeheader()
                    for r in rows:
                        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in ROW_FIELDS})
                paths.append(p)
            write_roa_comparison(paths, [f[1] for f in fig], [f[2] for f in fig], args.figure)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
