"""The one plain-text table renderer of the harness.

Every report or CLI that prints a grid of columns (`hil run`'s record table, `hil fuzz`'s
summary, the UMBmark results) lays it out here, so widths, alignment and rules are done once:

    >>> print("\\n".join(render([("name", "n"), ("abc", "12")], align="<>", rule="columns")))
    name   n
    ----  --
    abc   12

Cells are strings (callers format numbers their own way). Each column is as wide as its
widest cell; `align` gives one character per column, "<" left or ">" right (missing ones are
left-aligned); columns are separated by two spaces; trailing spaces are stripped.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Literal

Rule = Literal["columns", "line"]
SEP = "  "


def widths(rows: Sequence[Sequence[str]], *, shared: Iterable[Iterable[int]] = ()) -> list[int]:
    """Each column's width: its widest cell; the columns of each `shared` group get the widest
    of the group."""
    n = max((len(r) for r in rows), default=0)
    w = [max((len(r[i]) for r in rows if i < len(r)), default=0) for i in range(n)]
    for group in shared:
        cols = list(group)
        widest = max(w[i] for i in cols)
        for i in cols:
            w[i] = widest
    return w


def render(rows: Sequence[Sequence[str]], *, align: str = "", header: bool = True,
           rule: Rule | None = None, shared: Iterable[Iterable[int]] = (),
           pad_last: bool = True, closing_rule: bool = False) -> list[str]:
    """The table's lines. rows[0] is the header when `header` (a rule goes under it: "columns"
    draws one dash run per column, "line" one run as long as the header line); `shared`
    groups columns that get one width; pad_last=False leaves the last column unpadded and out
    of the width calculation (free text such as a reason); closing_rule repeats the rule
    after the last row."""
    if any(a not in "<>" for a in align):
        raise ValueError(f"align {align!r}: one '<' (left) or '>' (right) per column")
    if rule is not None and not header:
        raise ValueError("a rule goes under a header: pass header=True")
    rows = [tuple(r) for r in rows]
    sized = [r[:-1] for r in rows] if not pad_last else rows
    w = widths(sized, shared=shared)

    def line(r: Sequence[str]) -> str:
        cells = []
        for i, c in enumerate(r):
            if i >= len(w):
                cells.append(c)
            elif i < len(align) and align[i] == ">":
                cells.append(c.rjust(w[i]))
            else:
                cells.append(c.ljust(w[i]))
        return SEP.join(cells).rstrip()

    lines = [line(r) for r in rows]
    if rule is None:
        return lines
    text = SEP.join("-" * x for x in w) if rule == "columns" else "-" * len(lines[0])
    out = [lines[0], text, *lines[1:]]
    if closing_rule:
        out.append(text)
    return out


__all__ = ["render", "widths"]
