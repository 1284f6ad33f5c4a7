"""Bench (a): dsODO alone with two motor-controller emulators (fixtures/benches/
robot_emulated.toml, firmware/engine/mcemu.c, docs/engine.md "Motor-controller emulators").

The supervisor firmware runs on the vmcu; the engine answers on its motor-controller bus as
two dsPID boards would, with wheels that follow the `W` ramp exactly and drive the
kinematics. The test decides how the controllers misbehave (a reply lost, corrupted or
late, a wheel that is not what its encoder says) and checks what dsODO makes of it; the
harness plays the main board on the supervisor's UART2 (hil/robot/driver.py)."""

from __future__ import annotations

import math
import time

import pytest

from hil.engine import link
from hil.engine.bench import Bench, BenchError
from hil.engine.process import EngineProcess, SimLinkError
from hil.odometry import mm_per_count
from hil.report import Limits
from hil.robot.driver import MOTORS_RUN, RobotDriver, RobotError
from protocol import BAUD, HEARTBEAT_LOST_MS

HEARTBEAT_LOST = -40

LIMITS = Limits.load()["robot"]
BENCH = "robot_emulated"
MS = 1_000_000
OP_EQ = 0
WHEELBASE_MM = 185.2  # fixtures/robots/rino.toml, nominal = actual
MM_PER_COUNT = mm_per_count("rino")


@pytest.fixture
def robot():
    with RobotDriver.start(BENCH) as r:
        r.wait_ready()
        yield r


def distance(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def within(limit_name: str, value: float) -> None:
    limit = LIMITS[limit_name]
    assert limit.check(value), f"{limit_name} = {value:.3f} {limit.unit}, limits " \
                               f"{limit.describe()}: {limit.why}"


def until_status(robot: RobotDriver, code: int, timeout_ms: float = 50) -> bool:
    """Run until dsODO's latched status is `code`, looked at every ms (a later error would
    replace it)."""
    cond = link.cond_var(robot.odo.index, "status", OP_EQ, code)
    return robot.run_ms(timeout_ms, [cond], check_ms=1)


# ------------------------------------------------------------------ the bench


def test_the_bench_has_one_firmware_and_two_emulators_on_its_bus():
    b = Bench.load(BENCH)
    assert [n.name for n in b.nodes] == ["odo"]
    assert [(m.name, m.bus) for m in b.mcemus] == [("mc1", "uart1"), ("mc2", "uart1")]
    assert (b.robot.right, b.robot.left) == ("mc1", "mc2")


def test_emulator_tables_are_checked(tmp_path):
    def bench(extra: str) -> Bench:
        p = tmp_path / "b.toml"
        p.write_text('[[node]]\nname = "odo"\nfirmware = "dsodo"\n'
                     '[[bus]]\nname = "uart1"\nmaster = "odo"\n' + extra)
        return Bench.load(p)

    with pytest.raises(BenchError, match="did you mean 'accel_mm_s2'"):
        bench('[[mcemu]]\nname = "mc1"\naccel_mm_s = 5\n')
    with pytest.raises(BenchError, match="no bus 'uart2'"):
        bench('[[mcemu]]\nname = "mc1"\nbus = "uart2"\n')
    with pytest.raises(BenchError, match="must be unique"):
        bench('[[mcemu]]\nname = "odo"\n')
    with pytest.raises(BenchError, match="inputs are cs, txen, heartbeat"):
        bench('[[mcemu]]\nname = "mc1"\n[[net]]\nsource = "odo.cs1"\nsinks = ["mc1.int1"]\n')
    with pytest.raises(BenchError, match="joins its bus with"):
        bench('[[mcemu]]\nname = "mc1"\n[[bus]]\nname = "b2"\nmaster = "odo"\n'
              'slaves = ["mc1"]\n')
    with pytest.raises(BenchError, match="believes in a 58.0 mm wheel"):
        bench('[[mcemu]]\nname = "a"\nwheel_diameter_mm = 60\n[[mcemu]]\nname = "b"\n'
              '[robot]\nleft = "a"\nright = "b"\n')


# ------------------------------------------------------------------ bring-up


def test_the_supervisor_brings_both_emulated_controllers_up_as_1_and_2(robot):
    mc1, mc2 = robot.session.emulator("mc1"), robot.session.emulator("mc2")
    assert (mc1.id, mc2.id) == ("1", "2")
    assert robot.odo.read_var("mc1_ok") == 1 and robot.odo.read_var("mc2_ok") == 1
    s1 = mc1.state()
    assert s1.enabled and s1.status == 0 and s1.replies >= 1
    assert robot.status() == 0
    # they answer on the return wire under their own IDs, and nothing ever overlapped
    robot.run_ms(50)
    replies = mc1.uart_bytes()
    assert replies[:2] == b"@1" and mc2.uart_bytes()[:2] == b"@2"


def test_a_silent_controller_fails_the_bring_up():
    with RobotDriver.start(BENCH) as r:
        r.session.emulator("mc2").mute()
        with pytest.raises(RobotError, match="could not bring"):
            r.wait_ready()
        assert r.session.emulator("mc1").id == "1"
        assert r.session.emulator("mc2").id == "2", "it took its ID, it just never answers"


# ------------------------------------------------------------------ navigation


def test_goto_xy_reaches_its_target_in_the_truth(robot):
    robot.send("goto_xy", x=1000, y=500)
    robot.wait_var("arrived", 0, 1, 15_000, "arrival at (1000, 500)")
    robot.run_ms(500)
    truth = robot.truth()
    within("goto_xy", distance(truth, (1000, 500)))
    # perfect wheels: the odometry's only error is its own integer rounding
    assert distance(robot.pose(), truth) < 2.0


def test_the_heartbeat_reaches_both_emulators(robot):
    robot.run_ms(200)
    for name in ("mc1", "mc2"):
        s = robot.session.emulator(name).state()
        assert not s.hb_lost and s.hb_missed == 0


def test_a_heartbeat_gap_stops_the_emulated_wheels_and_dsodo_sends_the_setpoints_again(robot):
    """The emulators' heartbeat watchdog and their `G` state bits (stopped, status latched):
    after 8 ms without dsODO's TMR1 both wheels stand with setpoint 0; dsODO reads -40 from
    each (`e`, which clears it) and sends both setpoints again within 25 ms of the heartbeat's
    return (docs/dsodo.md "Supervising the controllers")."""
    robot.send("run_free", speed=200)
    robot.run_ms(500)
    emus = [robot.session.emulator(n) for n in ("mc1", "mc2")]
    t1 = robot.now_ns + 9 * MS
    robot.odo.hold_irq("T1", robot.now_ns + MS, t1)
    robot.run_ms(10)
    assert [(e.state().hb_missed, e.state().target_mm_s) for e in emus] == [(1, 0.0), (1, 0.0)]
    assert until_status(robot, HEARTBEAT_LOST), "dsODO reports the controllers' -40"
    robot.run_ms(25 - (robot.now_ns - t1) / MS)
    assert [e.state().target_mm_s for e in emus] == [200.0, 200.0], "the setpoints went again"
    assert [e.state().status for e in emus] == [0, 0], "dsODO read the controllers' status"
    assert robot.status() == HEARTBEAT_LOST


# ------------------------------------------------------------------ faults the test injects


def test_a_dropped_reply_is_latched_as_a_timeout_and_the_supervisor_keeps_running(robot):
    robot.send("run_free", speed=200)
    robot.run_ms(500)
    mc2 = robot.session.emulator("mc2")
    mc2.drop_replies(1)
    assert until_status(robot, -2), "dsODO latched its reply timeout"
    assert robot.odo.read_var("mc_timeouts") == 1 and mc2.state().dropped == 1
    assert robot.status() == -2
    cycles = robot.odo.read_var("cycles")
    robot.run_ms(200)
    assert robot.odo.read_var("cycles") >= cycles + 19, "the poll cycle goes on"
    assert robot.odo.read_var("motors_state") == MOTORS_RUN
    assert robot.odo.read_var("mc_timeouts") == 1 and robot.status() == 0
    # the counts the lost poll did not collect came with the next one
    robot.send("run_free", speed=0)
    robot.run_ms(800)
    assert distance(robot.pose(), robot.truth()) < 2.0


def test_a_corrupted_reply_checksum_is_latched_as_minus_1(robot):
    robot.send("run_free", speed=150)
    robot.run_ms(300)
    mc1 = robot.session.emulator("mc1")
    mc1.corrupt_checksum()
    assert until_status(robot, -1), "dsODO's receiver rejected the checksum"
    assert robot.status() == -1, "the main board reads it with e"
    assert mc1.state().corrupted == 1
    # the reply never matched: the supervisor then times it out too, and goes on
    assert until_status(robot, -2, timeout_ms=20)
    assert robot.status() == -2
    robot.run_ms(100)
    assert robot.odo.read_var("motors_state") == MOTORS_RUN and robot.status() == 0


# A reply 10 ms late misses its 7-tick window; it stays in the controller's buffer and goes
# out at its next TX enable ahead of the fresh one. dsODO takes the stale reply as the
# answer and lowers the enable while the fresh one's first byte is on the wire; that byte
# goes out whole (the bus learns a byte at its start) and collides with mc2's reply:
# dsODO's receiver reports it (-5). The 12 ms at the new delay hold one poll or two, by the
# poll's phase (a cycle in which something is reported runs a little longer): one late reply
# each.
@pytest.mark.parametrize("delay_ms,timeouts,status", [(2, (0, 0), 0), (10, (1, 2), -5)])
def test_a_late_reply_is_accepted_within_the_timeout_and_not_after(robot, delay_ms, timeouts,
                                                                   status):
    mc1 = robot.session.emulator("mc1")
    before = robot.odo.read_var("mc_timeouts")
    mc1.set_reply_delay(delay_ms * MS)
    robot.run_ms(12)  # a poll cycle at the new delay
    mc1.set_reply_delay(0)
    robot.run_ms(60)
    low, high = timeouts
    assert low <= robot.odo.read_var("mc_timeouts") - before <= high
    assert robot.status() == status
    assert robot.odo.read_var("motors_state") == MOTORS_RUN


def test_a_wheel_speed_error_on_both_wheels_scales_the_true_distance(robot):
    scale = 1.05
    for name in ("mc1", "mc2"):
        robot.session.emulator(name).set_speed_scale(scale)
    robot.send("go_distance", distance=1000)
    robot.wait_var("arrived", 0, 1, 15_000, "arrival of D 1000")
    robot.run_ms(500)
    odo, truth = robot.pose(), robot.truth()
    assert odo[0] == pytest.approx(1000, abs=12), "the odometry believes it got there"
    assert truth[0] / odo[0] == pytest.approx(scale, rel=2e-3)
    assert abs(truth[1]) < 1 and abs(odo[1]) < 1


def test_a_wheel_speed_error_on_one_wheel_turns_the_robot_unseen(robot):
    scale = 1.02
    mc1 = robot.session.emulator("mc1")  # the right wheel
    mc1.set_speed_scale(scale)
    robot.send("run_free", speed=200)
    robot.run_ms(3000)
    robot.send("run_free", speed=0)
    robot.run_ms(800)
    odo, truth = robot.pose(), robot.truth()
    assert abs(odo[2]) <= 0.2, "mode A holds the heading the odometry believes"
    # the right wheel went (scale - 1) x its measured travel further than the odometry knows
    measured_right_mm = mc1.state().counts_total * MM_PER_COUNT
    expected_deg = math.degrees((scale - 1) * measured_right_mm / WHEELBASE_MM)
    assert expected_deg > 3
    assert truth[2] - odo[2] == pytest.approx(expected_deg, abs=0.3)


# ------------------------------------------------------------------ determinism and speed


def scenario(quantum_ns: int = 0, ms: int = 3000) -> tuple[bytes, bytes, bytes]:
    """Telemetry, pose records and every emulator byte with its times, of one run."""
    b = Bench.load(BENCH)
    with RobotDriver.start(Bench(**{**b.__dict__, "quantum_ns": quantum_ns})) as r:
        r.wait_ready()
        r.session.emulator("mc2").drop_replies(1)
        r.send("set_telemetry", mode=1)
        r.send("goto_xy", x=500, y=300)
        r.run_ms(ms)
        telemetry = b"".join(p.packet().encode() for p in r.packets())
        emulated = b"".join(link.UART_REC.pack(*x) for n in ("mc1", "mc2")
                            for x in r.session.emulator(n).bytes)
        return telemetry, r.session.pose_bytes(), emulated


def test_bench_a_is_deterministic():
    first = scenario()
    assert len(first[0]) > 200 and len(first[1]) > 0 and len(first[2]) > 1000
    assert scenario() == first


def test_the_emulators_bytes_do_not_depend_on_the_quantum():
    """Every crossing is exact (docs/engine.md "Synchronisation"): the emulators decide after
    the supervisor has run the quantum, and what they start by its end ends after it."""
    reference = scenario(ms=1500)
    for q in (50_000, 10_000):
        assert scenario(q, ms=1500) == reference, f"quantum {q} ns"


def test_the_engine_refuses_emulators_it_cannot_wire():
    eng = EngineProcess.spawn()
    try:
        eng.add_node("odo", "dsodo")
        params = dict(start_id=ord("9"), wait_for_cs=True, hb_lost_ms=HEARTBEAT_LOST_MS,
                      latency_ns=20_000, accel_mm_s2=1000.0, decel_mm_s2=2500.0,
                      mm_per_count=MM_PER_COUNT, wheel_diameter_mm=58.0, current_offset_ma=0.0,
                      current_ma_per_mm_s=1.0)
        eng.queue(link.bus(BAUD, link.HOST_MASTER, 1, []))
        with pytest.raises(SimLinkError, match="master is a node"):
            _answer(eng, link.mcemu(0, "mc1", **params))
        eng.queue(link.bus(BAUD, 0, 1, []))
        with pytest.raises(SimLinkError, match="must be positive"):
            _answer(eng, link.mcemu(1, "mc1", **{**params, "accel_mm_s2": 0.0}))
        _answer(eng, link.mcemu(1, "mc1", **params))
        with pytest.raises(SimLinkError, match="no input int1"):
            _answer(eng, link.net(0, "cs1", [(link.EMU_REF | 0, "int1")]))
        with pytest.raises(SimLinkError, match="no emulator 3"):
            _answer(eng, link.net(0, "cs1", [(link.EMU_REF | 3, "cs")]))
        with pytest.raises(SimLinkError, match="MCEMU_CTL mc1: op 9"):
            _answer(eng, link.mcemu_ctl(0, 9))
        with pytest.raises(SimLinkError, match="no emulator 2"):
            eng.exchange(link.mcemu_query(2), link.MCEMU_INFO)
        state, _ = eng.exchange(link.mcemu_query(0), link.MCEMU_INFO)
        assert chr(state.id) == "9" and not state.enabled, "power-on, before START"
    finally:
        eng.close()


def _answer(eng: EngineProcess, request: bytes) -> None:
    """Send a request that has no answer of its own, then a STATS that has: errors raise."""
    eng.queue(request)
    eng.exchange(link.stats(), link.STATS_OUT)


def test_speed_of_bench_a(capsys):
    """The real-time factor of the bench (printed; no timed assertion: machines differ)."""
    virtual_ms = 10_000
    with RobotDriver.start(BENCH) as r:
        r.wait_ready()
        t0 = time.perf_counter()
        r.send("goto_xy", x=1500, y=500)
        r.run_ms(virtual_ms)
        wall = time.perf_counter() - t0
        assert r.odo.read_var("arrived") == 1
    with capsys.disabled():
        print(f"\nbench (a) {BENCH}: a {virtual_ms / 1000:.0f} s goto_xy in {wall:.3f} s wall: "
              f"{virtual_ms / 1000 / wall:.0f}x real time")
