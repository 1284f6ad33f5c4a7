"""Every figure of the simulator at full speed in one run, each against its target (issue "The
simulator at full speed"; docs/engine.md "Speed"):

    row                               time models      target
    closed loop, 1 controller         timed, zero      timed >= 200x real time
    2 controllers on one bus          timed, zero      timed >= 100x
    whole robot, 3 MCUs               timed, zero      timed >= 100x
    vmcu free-running, dsPID          timed, zero      timed >= 500x, zero-time >= 1000x
    1 ms lock-step from Python        timed            >= 100x
    fuzz cases/s, 1 worker            zero, timed      zero >= 20 000, timed >= 5 000 per core
    eight simulated bring-up boards   HIL_TIMING's     < 1.5 s wall

A model without a target is printed for comparison. Each figure is the best of --repeat runs
(the machine is shared), with the load average at the start and the end. The time model is
chosen through the harness's own knobs only (make_target("sim", timing=...), Bench.with_timing,
SimMcu --timing, the fuzz Config's timing), so whatever build a model runs on is the one
measured. The timed fuzz row judges with the zero-time model's windows: its findings are
counted, not a failure (docs/fuzzing.md "Known gaps"). With --prototypes, the two
synchronisation prototypes of docs/engine.md ("Why one process") follow.

    .venv/bin/python bench/engine_bench.py [--repeat 3] [--quick] [--json] [--prototypes]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import bringup_bench  # noqa: E402
import closed_loop_bench  # noqa: E402
import fuzz_bench  # noqa: E402
import robot_bench  # noqa: E402
import vmcu_bench  # noqa: E402

from hil.bringup import procedure  # noqa: E402
from hil.bringup.station import quiet_openhtf  # noqa: E402
from hil.engine.bench import DEFAULT_TIMING  # noqa: E402
from hil.engine.process import build_dir, node_object  # noqa: E402

FIRMWARE = "dspid"
BRINGUP_SLOTS = 8
XRT = "x real time"


@dataclass(frozen=True)
class Durations:
    """How much each figure runs: virtual seconds, fuzz cases."""

    closed_loop_s: float = 3.0
    robot_s: float = 20.0
    vmcu_s: float = 10.0
    lock_step_s: float = 2.0
    fuzz_cases: int = 4000


QUICK = Durations(closed_loop_s=0.2, robot_s=0.3, vmcu_s=0.3, lock_step_s=0.1, fuzz_cases=100)


@dataclass
class Row:
    """One figure: what, in which time model, its value and its target."""

    name: str
    model: str
    value: float
    unit: str
    target: float | None  # None: printed for comparison only
    below: bool = False  # the target is an upper bound (wall seconds), else a lower one
    note: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def met(self) -> bool | None:
        """Whether the value meets the target (None without one)."""
        if self.target is None:
            return None
        return self.value < self.target if self.below else self.value >= self.target

    def to_json(self) -> dict:
        """The row for --json."""
        d = asdict(self)
        d["comparison"] = None if self.target is None else "<" if d.pop("below") else ">="
        d["met"] = self.met
        return d


def best(repeat: int, figure: Callable[[], float]) -> float:
    """The largest of `repeat` runs of a figure."""
    return max(figure() for _ in range(max(1, repeat)))


def closed_loop_rows(mcs: int, goal: float, d: Durations, repeat: int) -> list[Row]:
    """Closed loop, `mcs` dsPID controllers on the supervisor bus, in both time models."""
    name = "closed loop, 1 controller" if mcs == 1 else f"{mcs} controllers on one bus"
    return [Row(name, t, closed_loop_bench.best(mcs, d.closed_loop_s, repeat, timing=t), XRT,
                goal if t == "timed" else None) for t in ("timed", "zero")]


def robot_rows(d: Durations, repeat: int) -> list[Row]:
    """The whole robot (dsODO + two dsPID, plants, kinematics), in both time models."""
    return [Row("whole robot, 3 MCUs", t,
                best(repeat, lambda t=t: robot_bench.robot_rtf(d.robot_s, timing=t)[0]), XRT,
                100.0 if t == "timed" else None) for t in ("timed", "zero")]


def vmcu_rows(d: Durations, repeat: int) -> list[Row]:
    """One dsPID free-running, the link idle, in both time models."""
    goals = {"timed": 500.0, "zero": 1000.0}
    return [Row("vmcu free-running, dsPID", t,
                best(repeat, lambda t=t: vmcu_bench.free_running(FIRMWARE, d.vmcu_s, t)[0]),
                XRT, goal) for t, goal in goals.items()]


def lock_step_row(d: Durations, repeat: int) -> Row:
    """One dsPID driven from Python in 1 ms steps (vmcu_bench starts it timed)."""
    return Row("1 ms lock-step from Python", "timed",
               best(repeat, lambda: vmcu_bench.lock_step(FIRMWARE, d.lock_step_s)), XRT, 100.0)


def fuzz_rows(d: Durations, repeat: int) -> list[Row]:
    """Oracle-checked campaign cases per second of one worker, in both time models."""
    rows = []
    for timing, goal in (("zero", 20000.0), ("timed", 5000.0)):
        runs = [fuzz_bench.campaign_rate(d.fuzz_cases, 1, timing) for _ in range(max(1, repeat))]
        top = max(runs, key=lambda r: r["cases_per_s_per_core"])
        note = f"{top['findings']} finding(s) in {top['cases']} cases"
        if timing == "timed" and top["findings"]:
            note += " (zero-time windows; docs/fuzzing.md \"Known gaps\")"
        rows.append(Row("fuzz cases/s, 1 worker", timing, float(top["cases_per_s_per_core"]),
                        "cases/s per core", goal, note=note,
                        extra={"findings": top["findings"], "cases": top["cases"]}))
    return rows


def bringup_row(repeat: int) -> Row:
    """Eight simulated good boards through the bring-up procedure at once, wall seconds."""
    quiet_openhtf()
    limits = procedure.load_limits()
    bringup_bench.station_run(1, limits=limits)  # warm: the first run imports the reports
    runs = [bringup_bench.station_run(BRINGUP_SLOTS, limits=limits)[:2]
            for _ in range(max(1, repeat))]
    wall, results = min(runs, key=lambda r: r[0])
    passed = sum(r.passed for r in results)
    return Row("eight simulated bring-up boards", DEFAULT_TIMING, wall, "s wall", 1.5,
               below=True, note=f"{passed} of {BRINGUP_SLOTS} passed",
               extra={"passed": passed})


def sync_prototypes(seconds: float) -> list[tuple[str, int, int, float]]:
    """(mode, nodes, quantum ns, x real time) of build/host/sync_proto."""
    exe = build_dir() / "sync_proto"
    rows = []
    for mode in ("coro", "proc"):
        for nodes in (1, 2, 3):
            for q in (1_000_000, 125_000):
                if mode == "proc" and nodes == 3 and q < 1_000_000:
                    continue  # 3 spinning processes on 2 cores: minutes per run
                out = subprocess.run([str(exe), mode, str(node_object(FIRMWARE)), str(nodes),
                                      str(q), str(seconds)], capture_output=True, text=True,
                                     timeout=120)
                m = re.search(r"([\d.]+) x real time", out.stdout)
                rows.append((mode, nodes, q, float(m.group(1)) if m else float("nan")))
    return rows


def format_value(row: Row) -> str:
    """'141x', '1919 cases/s', '1.23 s'."""
    if row.unit == XRT:
        return f"{row.value:.1f}x" if row.value < 100 else f"{row.value:.0f}x"
    if row.unit == "s wall":
        return f"{row.value:.2f} s"
    return f"{row.value:.0f}/s"


def format_target(row: Row) -> str:
    """'>= 200x', '< 1.5 s', '-' without one."""
    if row.target is None:
        return "-"
    unit = {XRT: "x", "s wall": " s"}.get(row.unit, "/s")
    return f"{'<' if row.below else '>='} {row.target:g}{unit}"


def format_row(row: Row) -> str:
    """One line of the table."""
    verdict = {True: "met", False: "not met", None: "(no target)"}[row.met]
    line = (f"{row.name:32} {row.model:6} {format_value(row):>10}   "
            f"{format_target(row):>11}  {verdict}")
    return line + (f"; {row.note}" if row.note else "")


def load_text(load: tuple[float, float, float]) -> str:
    """'0.31 0.42 0.50'."""
    return " ".join(f"{x:.2f}" for x in load)


def measure(d: Durations, repeat: int, emit: Callable[[Row], None]) -> list[Row]:
    """Every row, in the table's order; `emit` sees each as soon as it is measured."""
    rows: list[Row] = []
    steps: list[Callable[[], list[Row]]] = [
        lambda: closed_loop_rows(1, 200.0, d, repeat),
        lambda: closed_loop_rows(2, 100.0, d, repeat),
        lambda: robot_rows(d, repeat),
        lambda: vmcu_rows(d, repeat),
        lambda: [lock_step_row(d, repeat)],
        lambda: fuzz_rows(d, repeat),
        lambda: [bringup_row(repeat)],
    ]
    for step in steps:
        for row in step():
            rows.append(row)
            emit(row)
    return rows


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=None,
                    help="runs per figure; the best counts (default 3, --quick 1)")
    ap.add_argument("--quick", action="store_true", help="a smoke run: tiny durations")
    ap.add_argument("--robot-seconds", type=float, default=None,
                    help="virtual seconds of the whole-robot run (default 20, --quick 0.3)")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    ap.add_argument("--prototypes", action="store_true",
                    help="also run the synchronisation prototypes (docs/engine.md)")
    args = ap.parse_args(argv)
    if args.repeat is None:
        args.repeat = 1 if args.quick else 3
    return args


def main(argv: list[str] | None = None) -> int:
    """Print every figure against its target."""
    args = parse_args(argv)
    d = QUICK if args.quick else Durations()
    if args.robot_seconds is not None:
        d = Durations(**{**asdict(d), "robot_s": args.robot_seconds})
    repeat = max(1, args.repeat)
    start = os.getloadavg()
    if not args.json:
        print(f"load average {load_text(start)} at the start, {os.cpu_count()} cores; "
              f"best of {repeat} run(s) per figure{' (--quick)' if args.quick else ''}",
              flush=True)
        print(f"{'figure':32} {'model':6} {'value':>10}   {'target':>11}", flush=True)
    rows = measure(d, repeat, lambda r: None if args.json else print(format_row(r), flush=True))
    protos = sync_prototypes(0.2 if args.quick else 2.0) if args.prototypes else []
    end = os.getloadavg()
    if args.json:
        out = {"load_average_start": list(start), "load_average_end": list(end),
               "cores": os.cpu_count(), "repeat": repeat, "quick": args.quick,
               "durations": asdict(d), "rows": [r.to_json() for r in rows]}
        if args.prototypes:
            out["sync_prototypes"] = protos
        print(json.dumps(out, indent=1))
        return 0
    print_prototypes(protos)
    met = sum(r.met is True for r in rows)
    judged = sum(r.met is not None for r in rows)
    print(f"{met} of {judged} targets met; load average {load_text(end)} at the end")
    return 0


def print_prototypes(protos: list[tuple[str, int, int, float]]) -> None:
    """The synchronisation prototypes' figures, if run."""
    if not protos:
        return
    print("synchronisation prototypes (dsPID free-running):")
    names = {"coro": "one process, coroutines", "proc": "process per MCU, shm barrier"}
    for mode, nodes, q, x in protos:
        print(f"  {names[mode]:30} {nodes} MCU(s), quantum {q / 1000:6.0f} us: {x:7.1f}x")


if __name__ == "__main__":
    sys.exit(main())
