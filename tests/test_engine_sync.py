"""The engine's synchronisation scheme (docs/engine.md): bytes cross between MCUs exactly,
whatever the quantum; nets carry edges; the same bench gives the same bytes at the same ns."""

from __future__ import annotations

from dataclasses import replace

import pytest

from hil.engine import link
from hil.engine.bench import Bench, BenchError
from hil.engine.session import BenchSession
from hil.targets import make_target
from hil.targets.rig import Rig
from protocol import BYTE_NS

MS = 1_000_000
FRAME_NS = int(BYTE_NS)  # 10 bits at the catalogue's baud (a cycle's rounding may add 1 ns)


def _ping_pong(quantum_ns: int, timing: str = "zero") -> list[tuple[int, int, int, int]]:
    bench = replace(Bench.load("probe_pair").with_timing(timing), quantum_ns=quantum_ns)
    with BenchSession.start(bench) as s:
        s.node("a").uart_send(b"x")  # into a's RX from outside: a echoes it onto the bus
        out = s.run_until(6 * MS)
        return [(b.start_ns, b.done_ns, b.sender, b.byte) for b in out.bytes if b.bus == 0]


def test_an_echo_bounces_between_two_mcus_a_frame_per_hop():
    # zero-time firmware: each echo starts at the very cycle its byte lands
    hops = _ping_pong(0)
    assert len(hops) >= 30
    # a (the master) and b (its slave) alternate, each byte starting when the last ended
    assert [s for _t0, _t1, s, _b in hops[:6]] == [link.SENDER_MASTER, 0] * 3
    for (a0, a1, _s, _b), (b0, _b1, _s2, _b2) in zip(hops, hops[1:], strict=False):
        assert b0 == a1 or b0 == a1 + 1  # the receiver's echo starts as the byte lands
        assert a1 - a0 in (FRAME_NS, FRAME_NS + 1)
    assert {b for *_x, b in hops} == {ord("x")}


def test_in_the_timed_mode_an_echo_starts_after_the_receivers_isr_has_run():
    hops = _ping_pong(0, "timed")
    assert len(hops) >= 30
    gaps = [b0 - a1 for (_a0, a1, _s, _b), (b0, *_x) in zip(hops, hops[1:], strict=False)]
    # the RX interrupt's latency and the probe's code: a few microseconds, never zero
    assert all(500 < g < 20_000 for g in gaps), gaps


@pytest.mark.parametrize("timing", ["zero", "timed"])
@pytest.mark.parametrize("quantum_ns", [10_000, 50_000, 125_000])
def test_byte_times_between_mcus_do_not_depend_on_the_quantum(quantum_ns, timing):
    assert _ping_pong(quantum_ns, timing) == _ping_pong(0, timing)


def test_a_net_carries_one_mcus_output_edges_to_anothers_input():
    with BenchSession.start(Bench.load("probe_pair")) as s:
        a, b = s.node("a"), s.node("b")
        a.heartbeat_every(MS)  # a toggles LED1 every 100 heartbeats: b's INT0 counts them
        s.run_until(1005 * MS)
        assert a.read_var("hb_count") == 1005
        # LED1 rose at the 100th, 300th, ... pulse: five rising edges by 1005 ms
        assert b.read_var("hb_count") == 5


def _bus_bytes(quantum_ns: int) -> list:
    bench = Bench.load("motor_bus")
    bench = Bench(**{**bench.__dict__, "quantum_ns": quantum_ns})
    rig = Rig(make_target("sim", bench=bench), plant=None)
    try:
        rig.start()
        rig.set_speed(rig.mcs[0], 250)
        rig.run_ms(150)
        return [(r.t_ns, r.direction, r.text) for r in rig.bus.log]
    finally:
        rig.close()


def test_the_supervisor_bus_gives_the_same_bytes_at_the_same_ns_whatever_the_quantum():
    coarse, fine = _bus_bytes(125_000), _bus_bytes(25_000)
    assert len(coarse) > 20
    assert coarse == fine


def test_a_quantum_longer_than_a_uart_frame_is_refused():
    bench = Bench(**{**Bench.load("motor_bus").__dict__, "quantum_ns": 250_000})
    from hil.engine.process import SimLinkError

    with pytest.raises(SimLinkError, match="QUANTUM 250000 ns: must divide 1 ms and be at most"):
        BenchSession.start(bench)


def test_an_unknown_key_in_a_bench_file_names_the_nearest_valid_one(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[[node]]\nname = "m"\nfirmwar = "dspid"\n')
    with pytest.raises(BenchError, match="unknown key 'firmwar' \\(did you mean 'firmware'\\?\\)"):
        Bench.load(bad)


def test_a_bench_file_drives_the_rig_like_the_default_bench():
    rig = Rig(make_target("sim", bench="motor_bus"), plant=None)
    try:
        rig.start()
        assert [mc.read_status() for mc in rig.mcs] == [0, 0]
        rig.run_ms(100)
        assert all(len(mc.polls) >= 9 for mc in rig.mcs)
    finally:
        rig.close()


def test_a_time_model_given_to_a_bench_or_the_sim_target_reaches_every_node():
    robot = Bench.load("robot")
    assert {n.timing for n in robot.with_timing("zero").nodes} == {"zero"}
    assert robot.with_timing("") is robot  # "" keeps each node's own
    with pytest.raises(BenchError, match="timing 'fast': expected one of timed, zero"):
        robot.with_timing("fast")
    for timing in ("zero", "timed"):
        default_bus = make_target("sim", mcs=2, timing=timing)
        assert default_bus.timing == timing
        assert {n.timing for n in default_bus.bench().nodes} == {timing}
        file_bench = make_target("sim", bench="motor_bus", timing=timing)
        assert {n.timing for n in file_bench.bench().nodes} == {timing}
    with pytest.raises(ValueError, match="timing 'fast'"):
        make_target("sim", timing="fast")


def test_a_zero_time_sim_target_closes_the_loop_like_a_timed_one():
    rig = Rig(make_target("sim", mcs=1, timing="zero"), plant="rino")
    try:
        rig.start(assign_ids="1")
        assert rig.target.session.bench.nodes[0].timing == "zero"
        rig.set_speed(rig.mcs[0], 300)
        rig.run_ms(400)
        assert abs(rig.mcs[0].plant.speed_mm_s - 300) < 20
    finally:
        rig.close()


def test_hil_run_measures_a_scenario_on_a_bench_file(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "hil.cli", "run", "load_step", "--bench",
                           "photo1_bench", "--out", str(out), "--no-progress", "--no-plot"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "bench photo1_bench" in (out / "report.txt").read_text()


def test_hil_run_refuses_an_unknown_bench_before_writing_anything(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "hil.cli", "run", "load_step", "--bench",
                           "nosuch", "--out", str(out)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert "no bench 'nosuch'" in proc.stderr and "known benches: " in proc.stderr
    assert not out.exists()
