"""The paper's numbered equations and statements, and which entries cover them.

``ITEMS`` lists, in the paper's order, every numbered equation (1a)-(69) and every
assumption, lemma, remark and theorem (and the definitions of Sec. 3 and 3.1).  An
entry covers the items its ``equation`` label names (``items_of``): numbers and ranges
("3-5", "9, 65"), "p1".."p4" (Lemma 1), "A1".."A4", "Thm 1", "Rem 1" (Sec. 3) or
"Rem 1 (Sec. 4)", "Sec 3" / "Sec 3.1" and "B (...)" (Appendix B).  An item's status is
the most serious of its entries' (``SEVERITY``).
"""
from __future__ import annotations

import re

__all__ = ["ITEMS", "SEVERITY", "EXTENSION_TAGS", "items_of", "table", "order_key"]

_EQ = ["1a", "1b"] + [str(k) for k in range(2, 70)]


def _build_items():
    items = []
    for eq in _EQ:
        items.append(f"({eq})")
        if eq == "1b":
            items += [f"Assumption {k}" for k in range(1, 5)] + ["Sec. 3 definitions"]
        if eq == "8":
            items += ["Lemma 1", "Sec. 3.1 definitions"]
        if eq == "40":
            items.append("Remark 1 (Sec. 3)")
        if eq == "52":
            items.append("Theorem 1")
        if eq == "62":
            items.append("Remark 1 (Sec. 4)")
        if eq == "68":
            items.append("App. B")
    return items


ITEMS = _build_items()
# most serious first; an item holds only if every entry of it does (one not checkable entry: not checkable)
SEVERITY = ("violated", "inconsistent", "misprint", "not checkable", "holds")

_KEYWORDS = (
    (re.compile(r"\bp[1-4]\b"), "Lemma 1"),
    (re.compile(r"\bA([1-4])\b"), lambda m: f"Assumption {m.group(1)}"),
    (re.compile(r"\bThm 1\b"), "Theorem 1"),
    (re.compile(r"\bRem 1 \(Sec\. 4\)"), "Remark 1 (Sec. 4)"),
    (re.compile(r"\bRem 1\b"), "Remark 1 (Sec. 3)"),
    (re.compile(r"\bSec 3\.1\b"), "Sec. 3.1 definitions"),
    (re.compile(r"\bSec 3\b"), "Sec. 3 definitions"),
    (re.compile(r"^B \("), "App. B"),
)


EXTENSION_TAGS = ("yaw", "variant", "supervisor")   # entries of tpv_sym's extensions, variants and
#                     recovery supervisor (verify/yaw.py, variants.py, supervisor.py): they check no paper item


def items_of(label: str) -> list[str]:
    """The ITEMS an entry label names, in the paper's order (none for an extension's entry)."""
    if any(tag in label for tag in EXTENSION_TAGS):
        return []
    found, rest = set(), label
    for rx, item in _KEYWORDS:
        for m in list(rx.finditer(rest)):
            found.add(item(m) if callable(item) else item)
        rest = rx.sub(" ", rest)
    rest = re.sub(r"\([^)]*\)", " ", rest)          # "(box +)", "(corrected)", ...
    for m in re.finditer(r"\b(\d+)([ab]?)(?:-(\d+))?\b", rest):
        lo, suffix, hi = int(m.group(1)), m.group(2), m.group(3)
        if suffix:
            found.add(f"({lo}{suffix})")
            continue
        for k in range(lo, int(hi) + 1 if hi else lo + 1):
            if k == 1:
                found.update({"(1a)", "(1b)"})
            elif 2 <= k <= 69:
                found.add(f"({k})")
    return [i for i in ITEMS if i in found]


def table(entries):
    """[(item, status, methods, labels)] for every item; status 'missing' if no entry covers it."""
    rows = []
    for item in ITEMS:
        cov = [e for e in entries if item in (e.covers or items_of(e.equation))]
        if not cov:
            rows.append((item, "missing", [], []))
            continue
        status = min((e.status for e in cov), key=SEVERITY.index)
        methods = sorted({e.method for e in cov})
        labels = list(dict.fromkeys(e.equation for e in cov))
        rows.append((item, status, methods, labels))
    return rows


def order_key(entry):
    """Sort key: the entry's first item in the paper's order (entries naming none go last)."""
    cov = entry.covers or items_of(entry.equation)
    return ITEMS.index(cov[0]) if cov else len(ITEMS)
