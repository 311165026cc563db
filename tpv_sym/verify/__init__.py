"""Verification of the paper's derivations (`tpv-sym verify`).

Each group module yields Entries built from the package's own expressions
(closed_loop.controller_expressions, plant.plant_rhs), differentiated exactly
along the closed loop (core.Context.D), and checked by the methods of core.Checker:
floating point at random points of the theorem's domain (core.Sampler), CasADi's
symbolic zero test or 113-bit evaluation for identities, and interval proofs on
boxes (interval.py, bounds.py).  coverage.py lists the paper's items and which
entries cover them; the report (VERIFICATION.json) renders as VERIFICATION.md.
"""
from __future__ import annotations

import json
from pathlib import Path

from .. import interrupt, progress as progress_mod
from ..errors import ParameterError
from ..files import atomic_write
from ..params.core import Params
from . import (attitude, bounds, coverage, drag, extraction, kinematics, projection, steps, supervisor, translational,
               variants, yaw)
from .core import STATUSES, Checker, Context, Entry, Sampler, fmt_residual

__all__ = ["Path", "interrupt", "progress_mod", "atomic_write", "Params", "attitude", "bounds", "coverage", "drag",
           "extraction", "kinematics", "projection", "steps", "supervisor", "translational", "yaw", "STATUSES", "Checker",
           "Context", "Entry", "Sampler", "fmt_residual", "GROUPS", "count", "run", "settle", "statuses", "to_json", "load_json",
           "METHOD_ORDER", "table", "markdown"]

# One module per group of equations, each with entries(ck).  A new group (e.g. an extension's
# claims) is registered by adding its module here; its entries need not cover a paper item.
GROUPS = (kinematics, translational, projection, attitude, extraction, yaw, steps, bounds, variants, drag, supervisor)


def _iter(ck):
    for group in GROUPS:
        yield from group.entries(ck)


class _Counter(Checker):
    """A Checker that checks nothing: every method returns a placeholder Entry at once, so
    going through the groups with it counts the entries (for the progress total; about
    0.2 s, the expressions are still built)."""

    def _placeholder(self, eq, claim="", *args, **kwargs):
        return Entry(eq, claim, "none", "holds", 0.0, 0)

    identity = inequality = misprint = misprint_inequality = proof = _placeholder

    def statement(self, eq, claim, status, note, method="argument", witness=None, rests_on=()):
        return Entry(eq, claim, method, status, 0.0, 0)


def count(ctx: Context, method: str = "sample") -> int | None:
    """The number of entries ``run`` yields for ``method`` (None if the counting pass fails:
    then the progress bar shows no total)."""
    try:
        return sum(1 for _ in _iter(_Counter(ctx, Sampler(ctx.params, 1, 0), method=method)))
    except Exception:          # a group that looks at a result in a way the placeholder cannot serve
        return None


def run(samples: int = 200, seed: int = 0, params: Params | None = None, progress: bool = False,
        method: str = "sample", budget: float = 30.0) -> list[Entry]:
    """Every entry of the report, in the order of the paper's items (coverage.ITEMS).

    method: "sample", "interval" or "both" (core.Checker); budget: CPU seconds per entry for
    the interval prover and the high-precision evaluation.  With ``progress``, one tick per
    entry on stderr (progress.py), against the total that ``count`` finds by a checking-free
    pass, so it shows an ETA (from the mean time per entry so far; interval proofs cost
    more than most entries, so it is a rough one with ``method="both"``)."""

    out = []
    # A KeyboardInterrupt raised inside CasADi (its conversions to NumPy poll for signals)
    # becomes a SystemError: under the guard a signal waits for interrupt.check(), after
    # every entry, every box of the interval prover and every 113-bit point.
    with interrupt.guard():
        try:
            ctx = Context(params)
            ck = Checker(ctx, Sampler(ctx.params, samples, seed), method=method, budget=budget)
            total = count(ctx, method) if progress else None
            with progress_mod.bar(total, "verify", unit="entry", quiet=not progress) as bar:
                for e in _iter(ck):
                    e.covers = e.covers or coverage.items_of(e.equation)
                    out.append(e)
                    bar.set_postfix_str(f"({e.equation})")
                    bar.update(1)
                    interrupt.check()
        except KeyboardInterrupt as e:      # SIGINT/SIGTERM: the caller gets the finished entries
            e.entries = settle(out)
            raise
    return sorted(settle(out), key=coverage.order_key)


def _premises(e) -> list:
    """Entry.rests_on as a list of equations (one equation given as a string is one premise, not its characters)."""
    return [e.rests_on] if isinstance(e.rests_on, str) else list(e.rests_on)


def settle(entries):
    """The entries with every argument that rests on others (Entry.rests_on) holding only while each of them is
    in the report and holds, itself settled first (a premise that rests on a failing entry fails too): else not
    checkable, naming them; an argument that rests on itself, directly or through others, is circular and not
    checkable either (an argument never says 'holds' for premises that were not checked, were skipped, failed or
    are only argued from it).  Returns the list (changed in place)."""
    by_eq = {}
    for e in entries:
        by_eq.setdefault(e.equation, []).append(e)
    state = {}                  # id(entry) -> "open" while its premises are settled, then "done"

    def resolve(e, path):
        if state.get(id(e)) == "done" or e.status != "holds" or not _premises(e):
            state[id(e)] = "done"
            return
        state[id(e)] = "open"
        failing = []
        for q in _premises(e):
            if q not in by_eq:
                failing.append(f"{q} (not in this report)")
                continue
            for p in by_eq[q]:
                if state.get(id(p)) == "open":        # p is on the way to e: e rests on itself
                    failing.append(f"{q} (circular: {' -> '.join(path + [q])})")
                    break
                resolve(p, path + [q])
            else:
                sts = [p.status for p in by_eq[q]]
                if not all(s == "holds" for s in sts):
                    failing.append(f"{q} ({', '.join(sts)})")
        if failing:
            e.status, e.method = "not checkable", "none"
            e.note = f"The argument rests on entries that do not hold here: {'; '.join(failing)}.  {e.note}".strip()
        state[id(e)] = "done"

    for e in entries:
        resolve(e, [e.equation])
    return entries


def _groups(groups, what: str) -> list:
    """``groups`` (of statuses: ``groups`` or ``skip``) as a list of groups: each a module of GROUPS, named or
    given (a name: its module's, "drag" or "tpv_sym.verify.drag"), or a function ck -> entries; one group alone
    is a list of it.  Anything else, or an unknown name, is a ParameterError naming ``what`` (an unknown name
    in ``skip`` skipped nothing, in ``groups`` it was reported as a group that raised TypeError)."""
    if isinstance(groups, str) or callable(groups) or hasattr(groups, "entries"):
        groups = [groups]
    try:
        groups = list(groups)
    except TypeError:
        raise ParameterError(what, f"must be groups of verify.GROUPS (modules, their names or functions ck -> "
                             f"entries), got {type(groups).__name__}") from None
    names = {m.__name__.rsplit(".", 1)[-1]: m for m in GROUPS}
    out = []
    for g in groups:
        if isinstance(g, str):
            if g.rsplit(".", 1)[-1] not in names or g not in (g.rsplit(".", 1)[-1], names[g.rsplit(".", 1)[-1]].__name__):
                raise ParameterError(what, f"unknown group {g!r}; the groups are {', '.join(names)}")
            g = names[g.rsplit(".", 1)[-1]]
        elif not (hasattr(g, "entries") or callable(g)):
            raise ParameterError(what, f"{g!r}"[:60] + " is not a group (a module of verify.GROUPS, its name, or a "
                                 "function ck -> entries)")
        out.append(g)
    return out


def statuses(ck, skip=(), groups=None, until=None) -> dict:
    """{equation: status} of the entries that ``groups`` (default GROUPS; a module with entries(ck), its name such
    as "drag", or a function ck -> entries) but those in ``skip`` yield, checked by ``ck``: what a mutation study
    compares between a law and a mutated one (examples/verify_mutations.py, verify_law_mutations.py,
    tests/test_verify_mutations.py).  A group that raises ends with {its name: 'raised <exception>'} (never a
    status of an entry it did not check); ``until``: stop after the entry of that equation (the groups are lazy:
    the rest is not built; an equation the groups do not yield, as an entry a law without the variant lacks,
    runs them all).  An unknown group name, in ``groups`` or ``skip``, or an ``until`` that is not an equation
    (a string) is a ParameterError."""
    skip = _groups(skip, "skip")
    groups = GROUPS if groups is None else _groups(groups, "groups")
    if until is not None and not isinstance(until, str):
        raise ParameterError("until", f"must be the equation of an entry (a string such as '61'), got {until!r}"[:120])
    out, entries = {}, []
    for group in groups:
        if group in skip:
            continue
        name = getattr(group, "__name__", repr(group))
        try:
            for e in (group.entries(ck) if hasattr(group, "entries") else group(ck)):
                entries.append(e)
                if e.equation == until:
                    break
        except Exception as exc:        # noqa: BLE001 - a group refusing the (mutated) law
            out[name] = f"raised {type(exc).__name__}"
        if entries and entries[-1].equation == until:
            break
    return {**{e.equation: e.status for e in settle(entries)}, **out}


def to_json(entries, path=None, meta=None) -> str:
    text = json.dumps({"meta": meta or {}, "entries": [e.to_dict() for e in entries]}, indent=1) + "\n"
    if path:
        atomic_write(path, text)
    return text


def load_json(path):
    """(meta, entries) of a report written by to_json."""
    data = json.loads(Path(path).read_text())
    return data["meta"], [Entry(**d) for d in data["entries"]]


def _counts(entries, key, order):
    c = {k: 0 for k in order}
    for e in entries:
        c[getattr(e, key)] = c.get(getattr(e, key), 0) + 1
    return {k: v for k, v in c.items() if v}


METHOD_ORDER = ("symbolic", "mp-identity", "interval-proof", "sampled-identity", "sampled-inequality", "argument",
                "none")


def table(entries) -> str:
    lines = [f"{'eq.':<18} {'status':<13} {'method':<18} {'residual':>10}  claim"]
    for e in entries:
        lines.append(f"{e.equation:<18} {e.status:<13} {e.method:<18} {e.residual:>10.3g}  {e.claim[:80]}")
    st = _counts(entries, "status", STATUSES)
    lines.append(f"{len(entries)} entries: " + ", ".join(f"{v} {k}" for k, v in st.items()))
    me = _counts(entries, "method", METHOD_ORDER)
    lines.append("by method: " + ", ".join(f"{v} {k}" for k, v in me.items()))
    rows = coverage.table(entries)
    missing = [r[0] for r in rows if r[1] == "missing"]
    lines.append(f"coverage: {len(rows) - len(missing)} of {len(rows)} paper items"
                 + (f" (missing: {', '.join(missing)})" if missing else ""))
    return "\n".join(lines)


def _cell(s):
    return str(s).replace("|", "\\|").replace("\n", " ")


def _fmt_point(w):
    pt = w.get("point") or {}
    parts = []
    for k, v in pt.items():
        if isinstance(v, list):
            v = "[" + ", ".join(f"{x:.17g}" for x in v) + "]"
        else:
            v = f"{v:.17g}"
        parts.append(f"{k} = {v}")
    return "; ".join(parts)


def markdown(entries, samples: int, seed: int, method: str = "sample", budget: float = 30.0) -> str:
    """VERIFICATION.md, generated from the report."""
    st = _counts(entries, "status", STATUSES)
    me = _counts(entries, "method", METHOD_ORDER)
    rows = coverage.table(entries)
    ist = _counts([type("R", (), {"status": r[1]}) for r in rows], "status", STATUSES + ("missing",))
    out = ["# Verification of the paper's derivations", "",
           f"Generated by `tpv-sym verify --method {method} --samples {samples} --seed {seed} --budget {budget:g} "
           "--out VERIFICATION.json --markdown VERIFICATION.md`; do not edit by hand (a test checks it against "
           "VERIFICATION.json and re-runs the sampled checks and some proofs).", "",
           "Every claim is checked on the expressions tpv_sym computes. Methods:", "",
           "- `symbolic`: CasADi's `simplify` reduces lhs - rhs to zero.",
           "- `mp-identity`: an identity CasADi does not reduce is evaluated on CasADi's instruction list with "
           "113-bit mpmath numbers at the sampled points where the float residual is worst (fallback, stated as "
           "such: evidence at points, not a proof); misprints are confirmed both ways the same way.",
           "- `interval-proof`: an inequality on an explicit box of a few variables, decided by interval arithmetic "
           "over CasADi's instruction list with branch-and-bound (`tpv_sym/verify/interval.py`): every operation "
           "computed with python-flint's arb (proven error bounds) and rounded outward to doubles "
           "(`tpv_sym/verify/enclosure.py`), the mean-value form used only on boxes where no jump (sign, "
           "comparison, if_else condition) switches; `proved on <box>` with the depth reached, the boxes and the "
           "worst upper bound, or `counterexample at <point>` re-checked in floating point. A proved box with a "
           "sampled violation that a 300-bit enclosure at the point does not show to be rounding stops the run "
           "(a fault of the verifier, never a verdict).",
           "- `sampled-identity`, `sampled-inequality`: floating point at random points of the domain Theorem 1 "
           "assumes (`tpv_sym/verify/core.py`, `Sampler`), differentiated exactly along the closed-loop vector "
           "field (reference, disturbances, m and J free); used where a claim lives on the whole closed-loop state "
           "(too many variables for a box), and where a proof was left undecided (the note says so).",
           "- `argument`: decided by the stated argument or parameter arithmetic; `none`: not checkable, with the "
           "reason.", "",
           "`residual`: the worst relative residual (identities) or worst relative excess of the left side over "
           "the right (inequalities; <= 0 holds) at the samples. Every violation has a witness point, "
           "re-evaluated at 113 bits (section Witnesses).", "",
           f"**{len(entries)} entries: " + ", ".join(f"{v} {k}" for k, v in st.items()) + ".**", "",
           "By method: " + ", ".join(f"{v} {k}" for k, v in me.items()) + ".", "",
           "## Coverage of the paper", "",
           f"{len(rows)} items (every numbered equation, assumption, lemma, remark, the theorem and the "
           "definitions of Sec. 3 and 3.1): " + ", ".join(f"{v} {k}" for k, v in ist.items()) + ". An item's "
           "status is the most serious of its entries' (violated, inconsistent, misprint, not checkable, holds): it holds "
           "only if every entry of it does.",
           "", "| item | status | methods | entries |", "|---|---|---|---|"]
    for item, status, methods, labels in rows:
        out.append(f"| {item} | **{status}** | {', '.join(methods)} | {_cell('; '.join(labels))} |")
    out += ["", "## Entries", "", "| equation | claim | method | status | residual | note |", "|---|---|---|---|---|---|"]
    for e in entries:
        out.append(f"| {_cell(e.equation)} | {_cell(e.claim)} | {e.method} | **{e.status}** | "
                   f"{_cell(fmt_residual(e.residual))} | {_cell(e.note)} |")
    wits = [e for e in entries if e.witness]
    if wits:
        out += ["", "## Witnesses", "",
                "The point of each violation (full inputs in VERIFICATION.json). Closed-loop points: the sampler's "
                "inputs (x, xc, ref, snap, b, d, m, J, par, k in `core.Context.inputs`), with lhs and rhs "
                "re-evaluated at 113 bits. Where a claim holds at every sample, the witness is a point of a "
                "one-parameter family beyond the sampled range (`tpv_sym/verify/witness.py`: the sliding surface "
                "s1 = 0 with kappa1 at the sampler's lower bound and growing ||s2||), with the smallest ||s2|| at "
                "which the claim fails along it, or explicit points the entry names; constants the paper leaves "
                "unknown (mu1 of (35)) take the value "
                "the paper's definition gives on the sampler's domain.", ""]
        for e in wits:
            w = e.witness
            if "family" in w:
                head = (f"the point at ||s2|| = {w['s2_norm']:.6g} of {w['family']} (it fails there from ||s2|| = "
                        f"{w['threshold_s2_norm']:.6g}), component {w['component']}: lhs = {w['lhs_mp']:.10g}, rhs = "
                        f"{w['rhs_mp']:.10g} at 113 bits (float: {w['lhs']:.10g}, {w['rhs']:.10g})")
            elif "at" in w:
                head = (f"{w['at']}, point {w['sample']}, component {w['component']}: lhs = "
                        f"{w.get('lhs_mp', w['lhs']):.10g}, rhs = {w.get('rhs_mp', w['rhs']):.10g}"
                        f"{' at 113 bits' if 'lhs_mp' in w else ''} (float: {w['lhs']:.10g}, {w['rhs']:.10g})")
            elif "lhs_mp" in w:
                head = (f"sample {w['sample']}, component {w['component']}: lhs = {w['lhs_mp']:.10g}, rhs = "
                        f"{w['rhs_mp']:.10g} at 113 bits (float: {w['lhs']:.10g}, {w['rhs']:.10g})")
            elif "g" in w:
                head = f"g = lhs - rhs = {w['g']:.10g} > tol {w['tol']:g}"
            else:
                head = ", ".join(f"{k} = {v:.6g}" for k, v in w.items() if k != "point")
            out.append(f"- **{_cell(e.equation)}** ({e.status}): {head}; at {_cell(_fmt_point(w))}")
    return "\n".join(out) + "\n"
