"""The engine's figures in one run, each against its target (issue "One simulation engine"):

    closed loop, one controller          >= 200x real time
    two controllers on one bus           >= 100x real time
    the virtual dsPIC30F, free-running   >= 1000x real time
    oracle-checked fuzz cases per core   >= 20 000 per second

and, for the record of the design decision (docs/engine.md), the two synchronisation
prototypes side by side: one process with a coroutine per MCU, one process per MCU with a
barrier in shared memory. The load average is printed first: the machine is shared, so every
figure is the best of --repeat runs.

    .venv/bin/python bench/engine_bench.py [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import closed_loop_bench  # noqa: E402
import vmcu_bench  # noqa: E402

from hil.engine.process import build_dir, node_object  # noqa: E402
from hil.fuzz.campaign import Config, run  # noqa: E402

TARGETS = {"closed_loop_1": 200.0, "closed_loop_2": 100.0, "vmcu_free": 1000.0,
           "fuzz_per_core": 20000.0}


def fuzz_rate(cases: int) -> float:
    """Oracle-checked cases per second of one worker (one core), every fault class."""
    import time

    with tempfile.TemporaryDirectory() as d:
        t0 = time.monotonic()
        r = run(Config(cases=cases, seed=1, jobs=1, minimise=False, reproducers=Path(d)))
        wall = time.monotonic() - t0
    if r.failed:
        raise SystemExit(f"the fuzz campaign failed {r.failed} cases: not a clean firmware")
    return r.cases / wall


def sync_prototypes(seconds: float) -> list[tuple[str, int, int, float]]:
    """(mode, nodes, quantum ns, x real time) of build/host/sync_proto."""
    exe = build_dir() / "sync_proto"
    rows = []
    for mode in ("coro", "proc"):
        for nodes in (1, 2, 3):
            for q in (1_000_000, 125_000):
                if mode == "proc" and nodes == 3 and q < 1_000_000:
                    continue  # 3 spinning processes on 2 cores: minutes per run
                out = subprocess.run([str(exe), mode, str(node_object("dspid")), str(nodes),
                                      str(q), str(seconds)], capture_output=True, text=True,
                                     timeout=120)
                m = re.search(r"([\d.]+) x real time", out.stdout)
                rows.append((mode, nodes, q, float(m.group(1)) if m else float("nan")))
    return rows


def main() -> int:
    """Print every figure against its target."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the best counts")
    ap.add_argument("--seconds", type=float, default=3.0, help="virtual seconds per run")
    ap.add_argument("--fuzz-cases", type=int, default=4000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    r = max(1, args.repeat)
    load = os.getloadavg()
    figures = {
        "closed_loop_1": closed_loop_bench.best(1, args.seconds, r),
        "closed_loop_2": closed_loop_bench.best(2, args.seconds, r),
        "vmcu_free": max(vmcu_bench.free_running("dspid", 10.0)[0] for _ in range(r)),
        "fuzz_per_core": max(fuzz_rate(args.fuzz_cases) for _ in range(r)),
    }
    protos = sync_prototypes(2.0)
    if args.json:
        print(json.dumps({"load_average": load, "figures": figures, "targets": TARGETS,
                          "sync_prototypes": protos}, indent=1))
        return 0
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores "
          f"(best of {r})")
    labels = {"closed_loop_1": "closed loop, one controller", "closed_loop_2":
              "two controllers on one bus", "vmcu_free": "vmcu free-running (dsPID)",
              "fuzz_per_core": "fuzz cases per second, one core"}
    for k, label in labels.items():
        v, goal = figures[k], TARGETS[k]
        unit = "/s" if k == "fuzz_per_core" else "x real time"
        verdict = "met" if v >= goal else "not met"
        print(f"{label:34} {v:9.0f} {unit:12} target >= {goal:.0f}: {verdict}")
    print("synchronisation prototypes (dsPID free-running, 2 s virtual):")
    for mode, nodes, q, x in protos:
        name = {"coro": "one process, coroutines", "proc": "process per MCU, shm barrier"}
        print(f"  {name[mode]:30} {nodes} MCU(s), quantum {q / 1000:6.0f} us: {x:7.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
