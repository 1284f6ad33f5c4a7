"""Which run outcomes judge a board, and the yields counted from them (the batch summary of
records.py and `hil bringup report` of report.py count the same way).

A run that PASSed, FAILed or TIMED OUT (the board hung) is a verdict on the board. A run
ABORTED by the operator (Ctrl-C, SIGTERM) or ended by an ERROR (the station's trouble: a
target that did not open, a simulator killed from outside) says nothing about it: it is
counted apart, and a board's first and last outcomes are those of its first and last
verdicts. A board with no verdict yet is "unjudged" and in no yield.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

VERDICTS = frozenset({"PASS", "FAIL", "TIMEOUT"})
NO_VERDICT = frozenset({"ABORTED", "ERROR"})


def first_and_last(outcomes: Sequence[str]) -> tuple[str | None, str | None]:
    """A board's first and last verdicts (None when it has none)."""
    judged = [o for o in outcomes if o in VERDICTS]
    return (judged[0], judged[-1]) if judged else (None, None)


def yields(boards: Iterable[Sequence[str]]) -> dict[str, Any]:
    """From each board's run outcomes (oldest first): boards judged, passed, failed,
    unjudged, aborted and errored runs, yield (last verdict PASS) and first-pass yield (first
    verdict PASS), both None without a judged board."""
    judged = passed = first = unjudged = aborted = errors = 0
    for outcomes in boards:
        aborted += sum(o == "ABORTED" for o in outcomes)
        errors += sum(o == "ERROR" for o in outcomes)
        f, last = first_and_last(outcomes)
        if last is None:
            unjudged += 1
            continue
        judged += 1
        passed += last == "PASS"
        first += f == "PASS"
    return {"boards": judged, "passed": passed, "failed": judged - passed,
            "unjudged": unjudged, "aborted_runs": aborted, "error_runs": errors,
            "yield": passed / judged if judged else None,
            "first_pass_yield": first / judged if judged else None}
