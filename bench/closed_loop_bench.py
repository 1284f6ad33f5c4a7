"""Closed-loop real-time factor: simulated dsPID controllers on the bench engine, the rig
driving them as the tests do.

Virtual seconds per wall second for one and for two motor controllers on one bus, each
driving the Rino plant at 300 mm/s (about 60 encoder counts per ms), with the heartbeat, the
supervisor emulator and its 10 ms `A` poll running in the engine and the rig digesting what
comes back. Targets (issue "One simulation engine"): >= 200x (one controller), >= 100x (two).
Each figure is the best of --repeat runs: the machine is shared.

    .venv/bin/python bench/closed_loop_bench.py [--seconds 3] [--repeat 3] [--no-poll]
        [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hil.targets import make_target  # noqa: E402
from hil.targets.rig import Rig  # noqa: E402

TARGETS = {1: 200.0, 2: 100.0}


def measure(mcs: int, seconds: float, *, poll: bool = True, profile: bool = False,
            timing: str = ""):
    """Real-time factor of `seconds` of closed-loop running with `mcs` controllers (in the
    time model `timing`; "": HIL_TIMING's); the profile text when asked."""
    rig = Rig(make_target("sim", mcs=mcs, timing=timing), plant="rino")
    try:
        rig.start(assign_ids="12"[:mcs], poll=poll)
        for mc in rig.mcs:
            rig.set_speed(mc, 300)
        rig.run_ms(500)  # up to speed before timing
        polls_before = sum(len(mc.polls) for mc in rig.mcs)
        prof = cProfile.Profile() if profile else None
        n = int(seconds * 1000)
        t0 = time.perf_counter()
        if prof:
            prof.enable()
        rig.run_ms(n)
        if prof:
            prof.disable()
        wall = time.perf_counter() - t0
        polls = sum(len(mc.polls) for mc in rig.mcs) - polls_before
        speed = rig.mcs[0].plant.speed_mm_s
    finally:
        rig.close()
    if poll and polls < n // 10 * mcs * 0.9:
        raise SystemExit(f"only {polls} A polls answered in {n} ms: the loop is not running")
    if abs(speed - 300) > 20:
        raise SystemExit(f"the wheel runs at {speed:.0f} mm/s, not 300: the loop is not closed")
    text = ""
    if prof:
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(12)
        text = buf.getvalue()
    return seconds / wall, text


def best(mcs: int, seconds: float, repeat: int, **kw) -> float:
    """The best real-time factor of `repeat` runs."""
    return max(measure(mcs, seconds, **kw)[0] for _ in range(max(1, repeat)))


def main() -> int:
    """Print the real-time factors."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="virtual seconds per run")
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the best counts")
    ap.add_argument("--no-poll", action="store_true", help="without the 10 ms A poll")
    ap.add_argument("--profile", action="store_true", help="print a cProfile of each run")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    ok = True
    for mcs, goal in TARGETS.items():
        rtf = best(mcs, args.seconds, args.repeat, poll=not args.no_poll)
        verdict = "ok" if rtf >= goal else "below target"
        ok &= rtf >= goal
        print(f"closed loop, {mcs} controller(s): {rtf:6.1f}x real time "
              f"(target >= {goal:.0f}x: {verdict})")
        if args.profile:
            print(measure(mcs, args.seconds, poll=not args.no_poll, profile=True)[1])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
