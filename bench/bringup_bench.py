"""The bring-up station's figures (docs/bringup.md, "Speed"), each against its target:

    one simulated board through the whole procedure        < 5 s wall
    8 slots in parallel against one, boards per second     >= 4x
    a good board passes the procedure N times in a row     (--repeat, default 100)

Two ways of running the simulator: in virtual time (as fast as the engine goes: CPU-bound, so
8 slots share this machine's cores) and paced to wall time (`--pace`, each run returns no
earlier than its virtual time: a board's pace, I/O-bound like a real station). The good-board
runs vary the heartbeat's seeded jitter (20 us, a seed per run), so each is a different run.
With --profile, where one board's time goes (cProfile of the harness, CPU of the engine).

    .venv/bin/python bench/bringup_bench.py [--repeat 100] [--slots 8] [--profile] [--json]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hil.bringup import procedure  # noqa: E402
from hil.bringup.station import Station, open_slots, quiet_openhtf  # noqa: E402

TARGET_ONE_S = 5.0
TARGET_SPEEDUP = 4.0


def station_run(slots: int, *, pace: bool = False, seed: int = 1, jitter_ns: int = 0,
                limits=None, workers: str = "threads") -> tuple[float, list, float]:
    """(wall s, results, CPU s of the engines and slot processes) of one station run of
    `slots` good boards."""
    with tempfile.TemporaryDirectory() as tmp:
        st = Station(open_slots(slots, pace=pace, seed=seed, jitter_ns=jitter_ns),
                     [f"SN-{seed:03d}-{i:02d}" for i in range(slots)], out_dir=Path(tmp),
                     limits=limits, phase_timeout_s=300.0, workers=workers)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        results = st.run()
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    engine_cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, results, engine_cpu


def _cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def throughput(slots: int, pace: bool, limits, rounds: int, workers: str = "threads",
               one: float | None = None) -> dict:
    """Best of `rounds`: one board alone (unless given) and `slots` boards at once; the
    speed-up in boards per second and the CPU (harness, engines) per board."""
    if one is None:
        one = min(station_run(1, pace=pace, limits=limits)[0] for _ in range(rounds))
    best: tuple[float, list, float] | None = None
    for _ in range(max(1, rounds)):
        c0 = _cpu()
        wall, results, _ = station_run(slots, pace=pace, limits=limits, workers=workers)
        cpu = _cpu() - c0
        if best is None or wall < best[0]:
            best = (wall, results, cpu)
    assert best is not None
    many, results, cpu = best
    ok = sum(r.passed for r in results)
    return {"one_s": round(one, 3), f"{slots}_s": round(many, 3), "passed": ok,
            "speedup": round((slots / many) / (1 / one), 2),
            "cpu_per_board_s": round(cpu / slots, 3)}


def repeat(n: int, limits) -> dict:
    failures = []
    walls = []
    for i in range(n):
        wall, (r,), _ = station_run(1, seed=1000 + i, jitter_ns=20_000, limits=limits)
        walls.append(wall)
        if not r.passed:
            failures.append((i, r.failed_phase, r.message))
    return {"runs": n, "passed": n - len(failures), "failures": failures[:5],
            "mean_s": round(sum(walls) / len(walls), 3), "max_s": round(max(walls), 3)}


def profile(limits) -> str:
    """Where one board's time goes: cProfile of the phase bodies (they run on OpenHTF's phase
    threads, so each body is profiled on its own thread), their share of the wall time, the
    harness's CPU and the engine's."""
    prof = cProfile.Profile()
    spent = [0.0]
    orig = dict(procedure.BODIES)

    def wrap(fn):
        def body(p):
            t0 = time.perf_counter()
            prof.enable()
            try:
                return fn(p)
            finally:
                prof.disable()
                spent[0] += time.perf_counter() - t0
        return body

    procedure.BODIES.update({k: wrap(v) for k, v in orig.items()})
    try:
        self0 = resource.getrusage(resource.RUSAGE_SELF)
        wall, _, engine_cpu = station_run(1, limits=limits)
        self1 = resource.getrusage(resource.RUSAGE_SELF)
    finally:
        procedure.BODIES.update(orig)
    py_cpu = (self1.ru_utime - self0.ru_utime) + (self1.ru_stime - self0.ru_stime)
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(22)
    head = (f"one board: wall {wall:.2f} s, of which the phase bodies {spent[0]:.2f} s "
            f"(the rest: OpenHTF, the record); harness (Python) CPU {py_cpu:.2f} s, engine "
            f"CPU {engine_cpu:.2f} s\n")
    return head + s.getvalue()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=100, help="good-board runs in a row (0: none)")
    ap.add_argument("--slots", type=int, default=8)
    ap.add_argument("--rounds", type=int, default=2, help="best of ROUNDS for the timings")
    ap.add_argument("--no-pace", action="store_true", help="skip the wall-paced figures")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    t_start = time.perf_counter()
    cpu0 = os.times()
    quiet_openhtf()
    limits = procedure.load_limits()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (slots as threads "
          "unless said)", flush=True)
    out: dict = {}
    station_run(1, limits=limits)  # warm: the first run imports matplotlib, the scenario...
    out["virtual"] = throughput(args.slots, False, limits, args.rounds)
    v = out["virtual"]
    print(f"virtual time: one board {v['one_s']:.2f} s (target < {TARGET_ONE_S:g} s), "
          f"{args.slots} slots {v[f'{args.slots}_s']:.2f} s ({v['passed']} passed): "
          f"{v['speedup']:.2f}x the boards per second (target >= {TARGET_SPEEDUP:g}x)",
          flush=True)
    out["virtual_processes"] = vp = throughput(args.slots, False, limits, args.rounds,
                                               "processes", one=v["one_s"])
    print(f"virtual time, a process per slot: {args.slots} slots {vp[f'{args.slots}_s']:.2f} s "
          f"({vp['passed']} passed): {vp['speedup']:.2f}x; CPU per board {v['cpu_per_board_s']:.2f}"
          f" s (threads), {vp['cpu_per_board_s']:.2f} s (processes)", flush=True)
    if not args.no_pace:
        out["paced"] = throughput(args.slots, True, limits, 1)
        p = out["paced"]
        print(f"paced to wall time: one board {p['one_s']:.2f} s, {args.slots} slots "
              f"{p[f'{args.slots}_s']:.2f} s ({p['passed']} passed): {p['speedup']:.2f}x",
              flush=True)
    if args.repeat:
        out["repeat"] = r = repeat(args.repeat, limits)
        print(f"good board, heartbeat jitter 20 us, a seed per run: {r['passed']} of "
              f"{r['runs']} passed (mean {r['mean_s']:.2f} s, max {r['max_s']:.2f} s)"
              + (f"; failures: {r['failures']}" if r["failures"] else ""), flush=True)
    if args.profile:
        text = profile(limits)
        out["profile"] = text
        print(text)
    cpu1 = os.times()
    cpu = sum(b - a for a, b in zip(cpu0[:4], cpu1[:4], strict=True))
    print(f"(this benchmark: {time.perf_counter() - t_start:.0f} s wall, {cpu:.0f} s CPU; the "
          f"machine's load average now {os.getloadavg()[0]:.2f})")
    if args.json:
        print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
