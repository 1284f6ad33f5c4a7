"""The benchmark scripts run and report every figure they promise (never how fast: the
machine is shared and the simulator's speed changes; bench/ prints the figures)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# (figure, time model) of every row of the table, in its order; None: HIL_TIMING's
FIGURES = [
    ("closed loop, 1 controller", "timed"), ("closed loop, 1 controller", "zero"),
    ("2 controllers on one bus", "timed"), ("2 controllers on one bus", "zero"),
    ("whole robot, 3 MCUs", "timed"), ("whole robot, 3 MCUs", "zero"),
    ("vmcu free-running, dsPID", "timed"), ("vmcu free-running, dsPID", "zero"),
    ("1 ms lock-step from Python", "timed"),
    ("fuzz cases/s, 1 worker", "zero"), ("fuzz cases/s, 1 worker", "timed"),
    ("eight simulated bring-up boards", None),
]
# the rows measured without a target of their own, for comparison
UNTARGETED = {("closed loop, 1 controller", "zero"), ("2 controllers on one bus", "zero"),
              ("whole robot, 3 MCUs", "zero")}


def _engine_bench_quick() -> dict:
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / "engine_bench.py"), "--quick",
                           "--json"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


def _number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def test_engine_bench_quick_json_has_every_figure_numeric_with_its_target():
    out = _engine_bench_quick()
    assert out["quick"] is True and out["repeat"] == 1 and out["cores"] >= 1
    assert all(_number(x) for x in out["load_average_start"] + out["load_average_end"])
    rows = out["rows"]
    assert [r["name"] for r in rows] == [name for name, _ in FIGURES]
    assert [r["model"] for r in rows] == [model or rows[-1]["model"] for _, model in FIGURES]
    assert rows[-1]["model"] in ("timed", "zero")  # HIL_TIMING's, whichever it is
    for r in rows:
        assert {"name", "model", "value", "unit", "target", "met"} <= r.keys(), r
        assert _number(r["value"]) and r["value"] > 0, r
        assert isinstance(r["unit"], str) and r["unit"], r
        if (r["name"], r["model"]) in UNTARGETED:
            assert r["target"] is None and r["met"] is None, r
        else:
            assert _number(r["target"]) and isinstance(r["met"], bool), r
    fuzz = [r for r in rows if r["name"].startswith("fuzz")]
    assert all(_number(r["extra"]["findings"]) for r in fuzz)  # counted, whatever they are


def test_reader_damage_bench_reports_its_figures(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / "reader_damage_bench.py"),
                           "--files", "40", "--keep", str(tmp_path)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    line = proc.stdout.strip()
    assert line.startswith("40 damaged recordings in ") and "0 other exception(s)" in line
    assert "refused with RecordingError" in line and "peak RSS" in line
