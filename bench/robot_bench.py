"""The whole robot's real-time factor, and UMBmark end to end (issue "The dsODO supervisor
firmware, the whole robot ... and UMBmark").

1. Whole robot: fixtures/benches/robot.toml (dsODO + two dsPID on one clock, the Rino plants,
   the kinematics), driving at 300 mm/s in mode A with continuous telemetry on, timed over
   --seconds of virtual time in one engine run; best of --repeat. Target >= 50x.
   With --per-node, each node's share from the engine's counters (events, ISR calls, SFR
   accesses) to say where the time goes. Then bench (a), robot_emulated.toml: dsODO alone
   with both controllers emulated by the engine.
2. UMBmark: `hil umbmark`'s campaign (10 runs before + 10 after the correction, 4 m square,
   robot rino_umbmark) end to end, on as many engines at once as there are CPUs. Target < 60 s.

    .venv/bin/python bench/robot_bench.py [--seconds 20] [--repeat 3] [--skip-umbmark]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hil.engine import link  # noqa: E402
from hil.engine.bench import Bench  # noqa: E402
from hil.robot.driver import RobotDriver  # noqa: E402
from hil.robot.umbmark_run import Campaign, umbmark  # noqa: E402

TARGET_RTF = 50.0
TARGET_UMBMARK_S = 60.0


def robot_rtf(seconds: float, bench: str = "robot", timing: str = "") -> tuple[float, dict]:
    """Virtual seconds per wall second of a robot bench driving straight, every node in the
    time model `timing` ("": the bench's); engine stats."""
    with RobotDriver.start(Bench.load(bench).with_timing(timing)) as r:
        r.wait_ready()
        r.send("set_telemetry", mode=1)
        r.send("run_free", speed=300)
        r.run_ms(500)
        t0 = time.perf_counter()
        r.run_ms(seconds * 1000)
        wall = time.perf_counter() - t0
        stats = r.session.engine.exchange(link.stats(), link.STATS_OUT)[0]
        return seconds / wall, stats


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="virtual seconds timed")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-umbmark", action="store_true")
    ap.add_argument("--per-node", action="store_true", help="print the engine's counters")
    args = ap.parse_args(argv)

    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs")
    best, stats = 0.0, None
    for _ in range(args.repeat):
        rtf, st = robot_rtf(args.seconds)
        if rtf > best:
            best, stats = rtf, st
    verdict = "meets" if best >= TARGET_RTF else "misses"
    print(f"whole robot (3 MCUs + 2 plants + kinematics): {best:.1f}x real time "
          f"(best of {args.repeat} x {args.seconds:g} s; target >= {TARGET_RTF:g}x: {verdict})")
    if args.per_node and stats is not None:
        print(f"engine counters (events, ISR calls, Idle calls, SFR accesses per node): {stats}")
    emulated = max(robot_rtf(args.seconds, "robot_emulated")[0] for _ in range(args.repeat))
    print(f"bench (a), dsODO with both controllers emulated: {emulated:.1f}x real time")

    if not args.skip_umbmark:
        campaign = Campaign()
        t0 = time.perf_counter()
        out = umbmark(campaign)
        wall = time.perf_counter() - t0
        virtual = sum(len(r.path_true or ()) for r in out.runs_before + out.runs_after) * 0.1
        verdict = "meets" if wall < TARGET_UMBMARK_S else "misses"
        print(f"UMBmark 4 m, 2 x {2 * campaign.runs} runs on {os.cpu_count()} engines at once: "
              f"{wall:.1f} s wall for {virtual:.0f} s of robot time "
              f"({virtual / wall:.0f}x aggregate); target < {TARGET_UMBMARK_S:g} s: {verdict}; "
              f"E_max,syst {out.before.e_max_syst:.0f} -> {out.after.e_max_syst:.1f} mm "
              f"({out.reduction:.0f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
