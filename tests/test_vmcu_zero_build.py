"""The zero-time build of a node (docs/vmcu.md "Time"): nodes/zero/NAME.so is the same
firmware without timing points, loaded for zero-time nodes. It must behave exactly as the
timed build does in the zero-time mode, and refuse the timed mode."""

from __future__ import annotations

from dataclasses import replace

import pytest
from timed_trace_support import MS, Trace, recording

from hil.engine.bench import Bench, NodeSpec
from hil.engine.process import SimLinkError, build_dir, node_object
from hil.engine.session import BenchSession
from hil.robot.driver import RobotDriver

ZERO = build_dir() / "nodes" / "zero"
pytestmark = pytest.mark.skipif(not (ZERO / "dspid.so").exists(),
                                reason=f"{ZERO} is not built (make -C firmware)")


def _dspid_log(firmware: str) -> Trace:
    """A zero-time dsPID with encoder motion, a heartbeat and requests on its UART."""
    trace = Trace()
    bench = Bench(name="one", nodes=(NodeSpec(name="mc", firmware=firmware, timing="zero",
                                               presets={"cs": 1, "txen": 1}),))
    with recording(trace):
        s = BenchSession.start(bench)
        try:
            mcu = s.nodes[0]
            mcu.heartbeat_every(MS)
            requests = [b"@9W\x03\x01\x2c", b"@9A\x01", b"@9V\x01", b"@9e\x01", b"@9R\x01"]
            for k in range(40):
                mcu.encoder_segment(110 if k % 5 else -30, 10 * MS)
                raw = requests[k % len(requests)]
                mcu.uart_send(raw + bytes((sum(raw) & 0xFF,)))
                s.run_until(s.now_ns + 10 * MS, keep=False)
        finally:
            s.close()
    return trace


def test_a_zero_time_node_loads_the_zero_time_build():
    assert node_object("dspid", "zero") == ZERO / "dspid.so"
    assert node_object("dspid", "timed") == build_dir() / "nodes" / "dspid.so"
    assert node_object("dspid") == build_dir() / "nodes" / "dspid.so"


def test_the_zero_time_build_gives_the_same_log_as_the_timed_build_in_zero_time():
    timed_build = _dspid_log(str(build_dir() / "nodes" / "dspid.so"))
    zero_build = _dspid_log(str(ZERO / "dspid.so"))
    assert zero_build.records and zero_build.records == timed_build.records
    assert zero_build.frames == timed_build.frames


def test_the_whole_robot_in_zero_time_is_the_same_on_both_builds():
    def drive(firmware_dir) -> Trace:
        trace = Trace()
        b = Bench.load("robot")
        nodes = tuple(replace(n, timing="zero", firmware=str(firmware_dir / f"{n.firmware}.so"))
                      for n in b.nodes)
        with recording(trace):
            r = RobotDriver.start(replace(b, nodes=nodes))
            try:
                r.run_ms(300)
                r.send("set_telemetry", mode=1)
                r.send("goto_xy", x=600, y=300)
                r.run_ms(1200)
            finally:
                r.session.close()
        return trace

    zero_build, timed_build = drive(ZERO), drive(build_dir() / "nodes")
    assert zero_build.records and zero_build.records == timed_build.records


def test_the_zero_time_build_refuses_the_timed_mode():
    with BenchSession.start(Bench.single("dspid", timing="zero")) as s:
        s.nodes[0].set_timing(True)
        with pytest.raises(SimLinkError, match="zero-time build"):
            s.run_for(MS)
