"""Whole timed bench logs, reduced to digests: the regression record of the timed vmcu.

Each scenario runs a bench in the timed mode for a fixed stretch of virtual time with fixed
inputs and collects everything the engine reports (every bulk record as the engine packed
it: bytes on every wire, pin changes, PWM, plant steps, poses; every node frame: resets,
traps, I2C events) and every node's counters (cycles, idle cycles, ISR calls, preemptions,
resets). A digest of each is recorded in fixtures/golden/timed_traces.json; the test
(tests/test_vmcu_golden.py) runs the scenarios again and compares. The same firmware and
inputs must give the same digests whatever is changed inside the vmcu to make it faster
(docs/vmcu.md "Speed"); a change to the cost model changes them on purpose, and then the
record is made again:

    .venv/bin/python -m tests.timed_trace_support --record      # fixtures/golden/...
    .venv/bin/python -m tests.timed_trace_support --dump DIR    # the full logs, to diff
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from hil.engine import link  # noqa: E402
from hil.engine.bench import Bench  # noqa: E402
from hil.engine.session import BenchSession  # noqa: E402
from hil.robot.driver import RobotDriver  # noqa: E402
from hil.sim import link as v1  # noqa: E402
from hil.targets import make_target  # noqa: E402
from hil.targets.rig import Rig  # noqa: E402

RECORD = ROOT / "fixtures" / "golden" / "timed_traces.json"
MS = 1_000_000
# What the digests cover of each node's counters (the order of link.STATS_OUT's fields);
# register accesses and scheduler events count the vmcu's own work, not the firmware's.
STATS_KEPT = ("cycles", "idle_cycles", "isr_calls", "preemptions", "resets")


class Trace:
    """Everything a run reported, in the order the engine sent it."""

    def __init__(self) -> None:
        self.records: dict[int, list[bytes]] = {}
        self.frames: list[tuple[int, int, bytes]] = []

    def take(self, out: link.Outputs) -> None:
        for kind in sorted(out._raw):
            raw = out.raw(kind)
            if raw:
                self.records.setdefault(kind, []).append(raw)
        for node, kind, payload in out.node_frames:
            self.frames.append((node, kind, bytes(payload)))

    def digests(self, stats: list[dict[str, int]]) -> dict[str, object]:
        d: dict[str, object] = {}
        for kind, chunks in sorted(self.records.items()):
            raw = b"".join(chunks)
            d[f"records_{kind:#04x}"] = {"bytes": len(raw),
                                         "sha256": hashlib.sha256(raw).hexdigest()}
        h = hashlib.sha256()
        for node, kind, payload in self.frames:
            h.update(bytes((node, kind)) + len(payload).to_bytes(4, "little") + payload)
        d["node_frames"] = {"count": len(self.frames), "sha256": h.hexdigest()}
        d["stats"] = [{k: s[k] for k in STATS_KEPT} for s in stats]
        return d

    def dump(self, path: Path) -> None:
        """The whole log as text lines (for a diff between two builds)."""
        with path.open("w") as f:
            for kind, chunks in sorted(self.records.items()):
                for c in chunks:
                    f.write(f"rec {kind:#04x} {c.hex()}\n")
            for node, kind, payload in self.frames:
                f.write(f"frame {node} {kind:#04x} {payload.hex()}\n")


def _node_stats(session: BenchSession) -> list[dict[str, int]]:
    rows = []
    for h in session.nodes:
        s = h.stats()
        rows.append({k: int(s[k]) for k in STATS_KEPT})
    return rows


@contextlib.contextmanager
def recording(trace: Trace) -> Iterator[None]:
    """Every bench session started meanwhile reports its outputs into trace as well."""
    start, run_until = BenchSession.start, BenchSession.run_until

    def started(*a, **kw):
        s = start(*a, **kw)
        trace.take(s.start_outputs)
        return s

    def ran(self, *a, **kw):
        out = run_until(self, *a, **kw)
        trace.take(out)
        return out

    BenchSession.start = started  # type: ignore[method-assign]
    BenchSession.run_until = ran  # type: ignore[method-assign]
    try:
        yield
    finally:
        BenchSession.start = start  # type: ignore[method-assign]
        BenchSession.run_until = run_until  # type: ignore[method-assign]


def robot_navigation() -> tuple[Trace, list[dict[str, int]]]:
    """The whole robot (dsODO + two dsPID): bring-up, telemetry on, mode B to (800, 400) mm,
    then mode A at 250 mm/s on a new heading: floating-point odometry and navigation, the
    controllers' 1 ms loops, the 10 ms poll."""
    trace = Trace()
    with recording(trace):
        r = RobotDriver.start("robot")
    try:
        with recording(trace):
            r.run_ms(300)
            r.send("set_telemetry", mode=2)
            r.send("goto_xy", x=800, y=400)
            r.run_ms(1500)
            r.send("run_free", speed=250)
            r.send("set_heading", heading=90)
            r.run_ms(700)
        return trace, _node_stats(r.session)
    finally:
        r.session.close()


def dspid_arrival_fuzzed() -> tuple[Trace, list[dict[str, int]]]:
    """One dsPID, interrupt-arrival fuzzing on (jitter and stretch, seeded): encoder motion,
    a heartbeat every ms, requests on its UART, held interrupts."""
    trace = Trace()
    bench = Bench.single("dspid", presets={"cs": 1, "txen": 1}, timing="timed")
    with recording(trace):
        s = BenchSession.start(bench)
    try:
        mcu = s.nodes[0]
        mcu.set_timing(True, v1.Costs(jitter=3, stretch=1500), seed=7)
        mcu.heartbeat_every(MS)
        with recording(trace):
            s.run_until(20 * MS, keep=False)
        requests = [b"@9W\x03\x01\x2c", b"@9A\x01", b"@9P\x01", b"@9V\x01", b"@9e\x01",
                    b"@9R\x01"]
        for k in range(60):
            mcu.encoder_segment(97 if k % 7 else -45, 10 * MS)
            raw = requests[k % len(requests)]
            mcu.uart_send(raw + bytes((sum(raw) & 0xFF,)))
            if k % 11 == 5:
                mcu.hold_irq("U1RX", s.now_ns + 2 * MS, s.now_ns + 3 * MS)
            with recording(trace):
                s.run_until(s.now_ns + 10 * MS, keep=False)
        return trace, _node_stats(s)
    finally:
        s.close()


def motor_bus() -> tuple[Trace, list[dict[str, int]]]:
    """Two dsPID on one bus with the engine's supervisor emulator, heartbeat and plants, as
    the rig drives them: IDs assigned under chip select, 300 mm/s, the 10 ms poll."""
    trace = Trace()
    with recording(trace):
        rig = Rig(make_target("sim", mcs=2), plant="rino")
        try:
            rig.start(assign_ids="12", poll=True)
            for mc in rig.mcs:
                rig.set_speed(mc, 300)
            rig.run_ms(1200)
            session = rig.target.session
            return trace, _node_stats(session)
        finally:
            rig.close()


SCENARIOS: dict[str, Callable[[], tuple[Trace, list[dict[str, int]]]]] = {
    "robot_navigation": robot_navigation,
    "dspid_arrival_fuzzed": dspid_arrival_fuzzed,
    "motor_bus": motor_bus,
}


def digests(name: str) -> dict[str, object]:
    """Run one scenario; its digests."""
    trace, stats = SCENARIOS[name]()
    return trace.digests(stats)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--record", action="store_true", help=f"write {RECORD.relative_to(ROOT)}")
    ap.add_argument("--dump", type=Path, help="write each scenario's whole log into DIR")
    args = ap.parse_args(argv)
    out = {}
    for name, fn in SCENARIOS.items():
        trace, stats = fn()
        out[name] = trace.digests(stats)
        if args.dump:
            args.dump.mkdir(parents=True, exist_ok=True)
            trace.dump(args.dump / f"{name}.log")
    if args.record:
        RECORD.parent.mkdir(parents=True, exist_ok=True)
        RECORD.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    else:
        print(json.dumps(out, indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
