"""The mutation report: DIR/report.json, DIR/survivors/<id>.diff and the one-screen summary.

report.json (schema 1, docs/mutation.md "The report"):

    schema        1
    command       the command line, as run
    firmware      dspid | dsodo | common;  nodes: the node objects rebuilt per mutant
    tests         the pytest selection
    operators     the operators enumerated;  files: the --files globs ([] for all)
    seed, limit   the sample (limit null: every site)
    sites         mutants the filters left;  sampled: how many were taken
    timeout_s     the per-mutant test timeout
    baseline      {"build_s", "tests_s"}: the snapshot's build and the unmutated run
    wall_s        the whole run
    counts        {status: n} for killed, timeout, survived, stillborn, equivalent, unused, error
    score         (killed + timeout) / (killed + timeout + survived); null when none scored
    min_score     the --min-score threshold, or null
    mutants       one object each: id, operator, file, line, column, function, original,
                  replacement, status, build_s, test_s, detail, diff (text), diff_file
                  (survivors/<id>.diff for a survivor, else null)
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hil import tables
from hil.mutate.run import (
    EQUIVALENT,
    KILLED,
    STATUSES,
    STILLBORN,
    SURVIVED,
    TIMEOUT,
    Outcome,
    score,
)

SCHEMA = 1
SHOW_SURVIVORS = 20  # lines of the summary per group, so that it fits a screen
SHOW_OTHERS = 5
SURVIVORS = "survivors"
REPORT = "report.json"


@dataclass(frozen=True)
class RunInfo:
    """What was run, for the report's header."""

    command: str
    firmware: str
    nodes: Sequence[str]
    tests: Sequence[str]
    operators: Sequence[str]
    files: Sequence[str]
    seed: int
    limit: int | None
    sites: int
    jobs: int
    timeout_s: float
    baseline_build_s: float
    baseline_tests_s: float
    wall_s: float
    min_score: float | None


def counts(outcomes: Sequence[Outcome]) -> dict[str, int]:
    return {s: sum(o.status == s for o in outcomes) for s in STATUSES}


def _diff_name(o: Outcome) -> str:
    return f"{SURVIVORS}/{o.mutant.id}.diff"


def document(info: RunInfo, outcomes: Sequence[Outcome]) -> dict[str, Any]:
    """The report as a JSON-ready dict (the schema above)."""
    return {
        "schema": SCHEMA,
        "command": info.command,
        "firmware": info.firmware,
        "nodes": list(info.nodes),
        "tests": list(info.tests),
        "operators": list(info.operators),
        "files": list(info.files),
        "seed": info.seed,
        "limit": info.limit,
        "sites": info.sites,
        "sampled": len(outcomes),
        "jobs": info.jobs,
        "timeout_s": round(info.timeout_s, 1),
        "baseline": {"build_s": round(info.baseline_build_s, 2),
                     "tests_s": round(info.baseline_tests_s, 2)},
        "wall_s": round(info.wall_s, 1),
        "counts": counts(outcomes),
        "score": score(outcomes),
        "min_score": info.min_score,
        "mutants": [{
            "id": o.mutant.id,
            "operator": o.mutant.operator,
            "file": o.mutant.file,
            "line": o.mutant.line,
            "column": o.mutant.column,
            "function": o.mutant.function,
            "original": o.mutant.original,
            "replacement": o.mutant.replacement,
            "status": o.status,
            "build_s": round(o.build_s, 2),
            "test_s": round(o.test_s, 2),
            "detail": o.detail,
            "diff": o.diff,
            "diff_file": _diff_name(o) if o.status == SURVIVED else None,
        } for o in outcomes],
    }


def write(out: Path, doc: dict[str, Any], outcomes: Sequence[Outcome]) -> Path:
    """report.json and the survivors' diffs into `out` (created; stale diffs removed)."""
    out.mkdir(parents=True, exist_ok=True)
    diffs = out / SURVIVORS
    diffs.mkdir(exist_ok=True)
    for old in diffs.glob("*.diff"):
        old.unlink()
    for o in outcomes:
        if o.status == SURVIVED:
            (out / _diff_name(o)).write_text(o.diff, encoding="utf-8")
    path = out / REPORT
    path.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    return path


def _short(text: str, n: int = 60) -> str:
    text = " ".join(text.split())
    return text if len(text) <= n else text[:n - 3] + "..."


def summary(doc: dict[str, Any], out: Path) -> str:
    """The one-screen summary of a report."""
    c = doc["counts"]
    killed = c[KILLED] + c[TIMEOUT]
    scored = killed + c[SURVIVED]
    figure = "n/a (no mutant was scored)" if doc["score"] is None else f"{doc['score']:.3f}"
    limit = "every site" if doc["limit"] is None else f"seed {doc['seed']}"
    lines = [
        f"hil mutate {doc['firmware']}: {doc['sampled']} of {doc['sites']} mutants ({limit}),"
        f" {doc['jobs']} job(s); tests: {' '.join(doc['tests'])}",
        f"score {figure}: {killed} killed ({c[TIMEOUT]} by timeout) of {scored} scored, "
        f"{c[SURVIVED]} survived; not scored: {c[STILLBORN]} stillborn, {c[EQUIVALENT]} "
        f"equivalent, {c['unused']} unused, {c['error']} error(s)",
        f"wall {doc['wall_s']:.1f} s (snapshot build {doc['baseline']['build_s']:.1f} s, "
        f"unmutated tests {doc['baseline']['tests_s']:.1f} s, per-mutant timeout "
        f"{doc['timeout_s']:.0f} s)",
    ]
    # (verdict, heading, at most this many lines: the rest are in report.json)
    groups = [(SURVIVED, f"survivors (diffs in {out / SURVIVORS}):", SHOW_SURVIVORS),
              (TIMEOUT, "killed by timeout:", SHOW_OTHERS),
              (EQUIVALENT, "equivalent (listed, not run):", SHOW_OTHERS),
              ("error", "errors (not scored):", SHOW_OTHERS)]
    for status, title, most in groups:
        rows = [(m["id"], f"{m['file']}:{m['line']}:{m['column']}",
                 _short(f"{m['original']} -> {m['replacement']}")
                 if status == SURVIVED else _short(m["detail"]))
                for m in doc["mutants"] if m["status"] == status]
        if rows:
            lines.append(title)
            shown = tables.render(rows[:most], header=False, pad_last=False)
            lines.extend("  " + r for r in shown)
            if len(rows) > most:
                lines.append(f"  ... and {len(rows) - most} more (report.json)")
    lines.append(f"report: {out / REPORT}")
    return "\n".join(lines)
