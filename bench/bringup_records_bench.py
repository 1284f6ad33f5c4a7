"""What the bring-up records cost a board, and how long a report takes.

    .venv/bin/python bench/bringup_records_bench.py [--boards 50] [--report-runs 2000]
        [--db URL]

1. Records: `--boards` real OpenHTF tests (three phases, four measurements, a 20 kB step
   response PNG attached), each with the station's output callbacks; the time of the two
   callbacks per board: OpenHTF's JSON record + the HTML report (written atomically), and the
   database transaction (SQLite in a temporary folder unless --db).
2. Report: `--report-runs` runs stored straight into a fresh database (seeded values), then
   `build_report` over them and the histograms drawn.

Prints median and 90th percentile per callback and the report's times; the test suite asserts
nothing on these.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from bringup_support import run_board, step_png  # noqa: E402
from openhtf.util import console_output  # noqa: E402

from hil.bringup import db as station_db  # noqa: E402
from hil.bringup import records  # noqa: E402
from hil.bringup.report import build_report, write_histograms  # noqa: E402


def _timed(fn: Any, times: list[float]) -> Any:
    def wrapper(record: Any) -> None:
        t0 = time.perf_counter()
        fn(record)
        times.append(time.perf_counter() - t0)
    return wrapper


def _pct(values: list[float], q: float) -> float:
    return sorted(values)[min(len(values) - 1, int(q * len(values)))]


def bench_records(out: Path, boards: int, url: str | None) -> None:
    files_cb, db_cb = records.output_callbacks(out, batch="BENCH", station="bench",
                                               db_url=url)
    t_files: list[float] = []
    t_db: list[float] = []
    cbs = [_timed(files_cb, t_files), _timed(db_cb, t_db)]
    png = step_png(0)  # a real PNG, padded to a step response plot's usual size
    png = png + b"\0" * max(0, 20_000 - len(png))
    rng = random.Random(1)
    for i in range(boards):
        run_board(f"BENCH-{i:04d}", vbus=rng.gauss(12.0, 0.15), rise_ms=rng.gauss(90, 10),
                  slot=i % 4, batch="BENCH", station="bench", callbacks=cbs, png=png)
    for name, t in (("JSON record + HTML report", t_files),
                    (f"database ({'sqlite' if url is None else url.split(':')[0]})", t_db)):
        print(f"  {name:<34} median {1000 * statistics.median(t):6.2f} ms   "
              f"p90 {1000 * _pct(t, 0.9):6.2f} ms   ({len(t)} boards)")


def bench_report(out: Path, runs: int) -> None:
    db = station_db.StationDB(station_db.default_url(out))
    rng = random.Random(2)
    template = records.run_from_record(run_board("TEMPLATE", png=b""), batch="R", station="s")
    t0 = time.perf_counter()
    for i in range(runs):
        run = dict(template, serial=f"R-{i:05d}", start_ms=template["start_ms"] + i,
                   batch=f"R{i // 500}")
        run["phases"] = [dict(ph, measurements=[
            dict(m, value=(m["value"] + rng.gauss(0, 0.05 * abs(m["value"]) + 0.01)
                           if isinstance(m["value"], float) else m["value"]))
            for m in ph["measurements"]]) for ph in template["phases"]]
        db.store_run(run)
    t_store = time.perf_counter() - t0
    t0 = time.perf_counter()
    rep = build_report(db)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    pngs = write_histograms(rep, out / "plots")
    t_plots = time.perf_counter() - t0
    db.close()
    print(f"  stored {runs} runs one transaction each: {t_store:.2f} s "
          f"({1000 * t_store / runs:.2f} ms a run)")
    print(f"  build_report over {runs} runs: {t_build:.2f} s; {len(pngs)} histograms: "
          f"{t_plots:.2f} s")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--boards", type=int, default=50)
    ap.add_argument("--report-runs", type=int, default=2000)
    ap.add_argument("--db", metavar="URL", help="database for part 1 (default: sqlite)")
    args = ap.parse_args()
    console_output.CLI_QUIET = True  # no OpenHTF banner per board
    with tempfile.TemporaryDirectory(prefix="bringup-bench-") as tmp:
        print(f"records, per board ({args.boards} real OpenHTF runs):")
        bench_records(Path(tmp) / "rec", args.boards, args.db)
        print("report:")
        bench_report(Path(tmp) / "rep", args.report_runs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
