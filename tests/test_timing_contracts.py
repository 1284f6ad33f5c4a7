"""The timing contracts of the seed article, measured on the whole robot (fixtures/benches/
robot.toml) and on one dsPID alone, in virtual time (docs/dsodo.md "Timing", docs/dspid.md
"Timing"):

* dsODO polls both motor controllers every 10 ms (`G`, the seed's `A` and the controller's state);
* dsPID runs its speed loop (ramp, PID, PWM duty) once per supervisor heartbeat, 1 ms, on the
  heartbeat's edge and not on a clock of its own;
* dsODO runs its angle PID every 10 ms and, in modes B and C, its distance PID every 50 ms;
* LED1 is steady while a board waits (dsPID for its enable, dsODO for the bring-up of its
  controllers), then blinks 200 ms on / 800 ms off.

Time is read from the records the engine makes: every byte on the motor bus with the instant
its start bit began (link.BusByte.start_ns), pin edges and PWM duty changes (PinChange,
PwmChange t_ns). The simulator is deterministic, so each bound below is a property of the
firmware, not of the host's load.
"""

from __future__ import annotations

import bisect
import random
from collections import Counter
from dataclasses import dataclass

import pytest
from dspid_support import DsPid

from hil.engine import link
from hil.robot.driver import MOTORS_FAILED, RobotDriver, RobotError
from hil.sim.link import PinChange, PwmChange
from protocol import BYTE_NS, FCY_HZ, Decoder, PacketEvent
from protocol.catalog import default as catalog
from protocol.nodes import mc as cmds

MS = 1_000_000
# Both firmwares' 1 ms tick is TMR1 at TIMEBASE_PERIOD_CYCLES = (FCY_HZ + 500) / 1000 cycles
# (firmware/dsodo/timebase.h, firmware/dspid/timebase.h): Fcy / 1000 is not a whole number of
# cycles, so a tick is 29 491 Tcy = 999 993.2 ns.
TICK_NS = (FCY_HZ + 500) // 1000 * 1e9 / FCY_HZ
BROADCAST_ID = str(catalog().constants["broadcast_id"])
MC_IDS = {"mc1": "1", "mc2": "2"}  # the IDs dsODO assigns (docs/dsodo.md "Bring-up")

# The contracts (the seed's numbers).
POLL = cmds.ReadAllState.COMMAND.cmd  # dsODO's poll, `G`
SETPOINT = cmds.SetSpeedNoRearm.COMMAND.cmd  # dsODO's wheel setpoints, `S` (never re-arm a trip)
POLL_MS = 10
SPEED_LOOP_MS = 1
ANGLE_PID_MS = 10
DISTANCE_PID_MS = 50
# A setpoint (`S`) leaves when the main loop's step that computed it ends and the bus is
# free, so its time after the tick varies with the step's path: the float library work of a
# navigation step (sqrtf, atan2f, sinf/cosf: about 7 000 cycles, 0.24 ms, docs/vmcu.md
# "Charged library time") and a byte in flight. Three byte times (0.52 ms) bound that; a PID
# run at another period, or from the main loop unsynchronised to the ticks, is far outside.
SETPOINT_TOL_NS = 3 * BYTE_NS
LED1_ON_MS, LED1_OFF_MS = 200, 800


# ------------------------------------------------------------------ the motor bus


@dataclass(frozen=True)
class BusPacket:
    """One packet on the motor-controller bus: who sent it, when its first byte started."""

    start_ns: int
    done_ns: int
    id: str
    cmd: str
    data: bytes


class MotorBus:
    """Every byte on the robot's motor-controller bus from now on, framed into packets per
    sender (the supervisor on the down wire, each controller on the return wire)."""

    def __init__(self, robot: RobotDriver) -> None:
        self.robot = robot
        self.bytes: list[link.BusByte] = []
        robot.on_outputs(lambda out: self.bytes.extend(b for b in out.bytes
                                                        if b.bus != link.NO_BUS))

    def packets(self, node: str, cmd: str | None = None, since_ns: int = 0) -> list[BusPacket]:
        """The packets node ("odo", "mc1", "mc2") put on the bus (of one command letter)."""
        index = self.robot.session.node(node).index
        sent = [b for b in self.bytes if b.node == index]
        got = []
        for ev in Decoder().feed(bytes(b.byte for b in sent)):
            if isinstance(ev, PacketEvent):
                first, last = sent[ev.offset], sent[ev.offset + 4 + len(ev.data)]
                got.append(BusPacket(first.start_ns, last.done_ns, chr(ev.id), chr(ev.cmd),
                                     ev.data))
        return [p for p in got if p.start_ns >= since_ns and (cmd is None or p.cmd == cmd)]


@pytest.fixture
def robot():
    with RobotDriver.start("robot") as r:
        yield r


@pytest.fixture
def bus(robot):
    """The motor bus recorded from power-on, the controllers brought up."""
    recorder = MotorBus(robot)
    robot.wait_ready()
    return recorder


def rising_edges(node, pin: str, since_ns: int = 0) -> list[int]:
    return [e.t_ns for e in node.events
            if isinstance(e, PinChange) and e.pin == pin and e.value == "1" and e.t_ns >= since_ns]


def assert_periodic(times: list[int], period_ns: float, tol_ns: float, what: str) -> None:
    """Every interval is period_ns within tol_ns, and so is the whole span divided by the
    number of intervals within tol_ns / n (the mean period, exact to that)."""
    assert len(times) >= 2, f"{what}: {len(times)} instants, no period to measure"
    gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
    off = Counter(g for g in gaps if abs(g - period_ns) > tol_ns)
    assert not off, (f"{what}: {off.total()} of {len(gaps)} intervals off, expected "
                     f"{period_ns:.0f} ± {tol_ns:.0f} ns; the commonest (ns: how many): "
                     f"{dict(off.most_common(6))}")
    span = times[-1] - times[0]
    assert abs(span - len(gaps) * period_ns) <= tol_ns, (
        f"{what}: {len(gaps)} intervals span {span} ns, expected {len(gaps) * period_ns:.0f} "
        f"± {tol_ns:.0f} ns")


# ------------------------------------------------------------------ (a) the 10 ms poll


def test_dsodo_polls_each_controller_every_10_ms(robot, bus):
    """The seed: "Every 10 ms, an All_Parameters_Ask function (speed, position, and current)
    is enabled". One broadcast poll per period, `G` (the seed's `A` with the controller's state
    bits, docs/dsodo.md "Supervising the controllers"), which both controllers answer.

    Tolerance: one byte time (173.6 us at 57 600 baud) on each interval. The poll is queued at
    the 1 ms tick (TMR1, 29 491 Tcy = 999 993.2 ns) and its first byte starts when the main
    loop hands it to UART1, a fixed latency after the tick (18.6 us) that varies by
    nanoseconds; the bus is idle at a poll tick (the 10 ms budget, docs/dsodo.md), so no byte
    in progress can delay it. A reply starts when its controller's main loop has the request
    and its TX enable (measured within +-7 us). A poll period of 9 or 11 ms is off by 1 ms
    on every interval; over the 1.2 s measured the mean period is exact to 1.5 us."""
    robot.send("set_telemetry", mode=2)      # the supervisor busy meanwhile: telemetry ...
    robot.send("goto_xy", x=600, y=300)      # ... and setpoints (`S`) on the same bus
    robot.run_ms(100)
    since = robot.now_ns
    robot.run_ms(1200)
    polls = bus.packets("odo", POLL, since)[:-1]  # the last may be unanswered yet
    period, tol = POLL_MS * TICK_NS, BYTE_NS
    assert len(polls) >= 100
    for mc, mc_id in MC_IDS.items():
        heard = [p for p in polls if p.id in (BROADCAST_ID, mc_id)]
        assert heard == polls, f"{mc} is not addressed by every poll"
        assert_periodic([p.start_ns for p in heard], period, tol, f"`{POLL}` requests to {mc}")
        replies = bus.packets(mc, POLL, since)
        for req, nxt in zip(polls, polls[1:] + [None], strict=False):
            answered = [r for r in replies if r.start_ns > req.done_ns
                        and (nxt is None or r.start_ns < nxt.start_ns)]
            assert len(answered) == 1, (
                f"{mc} answered the poll at {req.start_ns} ns {len(answered)} times")
        assert_periodic([r.start_ns for r in replies[:len(polls)]], period, tol,
                        f"{mc}'s `{POLL}` replies")
    assert robot.odo.read_var("poll_overruns") == 0


# ------------------------------------------------------------------ (b) the 1 ms speed loop


def pwm_changes(node, since_ns: int) -> list[int]:
    return [e.t_ns for e in node.events if isinstance(e, PwmChange) and e.t_ns >= since_ns]


def changes_per_interval(edges: list[int], changes: list[int]) -> list[int]:
    """How many duty changes fall in each interval [edge k, edge k + 1)."""
    per = [0] * (len(edges) - 1)
    for t in changes:
        k = bisect.bisect_right(edges, t) - 1
        if 0 <= k < len(per):
            per[k] += 1
    return per


def test_dspid_updates_the_pwm_once_per_supervisor_heartbeat(robot, bus):
    """While the ramp moves the speed reference (1 mm/s per step towards 300 mm/s), every
    step of the speed loop changes the duty: one PWM change in every 1 ms interval between
    two of dsODO's heartbeat edges (RB5), on both controllers. A loop every 2 ms leaves every
    other interval without one. (Tolerance: none on the count; the change lands after its
    edge by the control step and the PWM period boundary, 10-50 us, at most 0.27 ms when the
    main loop was busy, docs/dspid.md "Timing".)"""
    robot.run_ms(20)
    since = robot.now_ns
    robot.send("run_free", speed=300)
    robot.run_ms(300)
    edges = rising_edges(robot.odo, "hb", since)
    assert_periodic(edges, SPEED_LOOP_MS * TICK_NS, 10_000, "dsODO's heartbeat")
    for mc in MC_IDS:
        changes = pwm_changes(robot.session.node(mc), since)
        assert changes, f"{mc}: the duty never changed"
        first = bisect.bisect_right(edges, changes[0]) - 1
        window = edges[first: first + 201]    # 200 heartbeats of the ramp
        assert len(window) == 201
        per = changes_per_interval(window, changes)
        wrong = {k: n for k, n in enumerate(per) if n != 1}
        assert not wrong, (f"{mc}: {len(wrong)} of {len(per)} heartbeat intervals without "
                           f"exactly one change of the duty (interval: changes): "
                           f"{dict(list(wrong.items())[:12])}")


def test_dspid_runs_its_speed_loop_on_the_heartbeat_edge_not_on_its_own_clock():
    """dsPID alone, its heartbeat at irregular instants 0.6-1.4 ms apart (all within the 5 ms
    that count as a loss): the duty still changes exactly once between any two edges while the
    loop drives towards 300 mm/s (no wheel: the error stays, the output integrates until it
    saturates after about 100 steps). A loop on dsPID's own 1 ms TMR1 puts none in a short
    interval and two in a long one; a loop every second edge, none in every other."""
    rng = random.Random(8)
    with DsPid.start() as board:
        board.mcu.set_pin("txen", 1)
        board.mcu.set_pin("cs", 1)
        board.run_ms(2)
        edges = []
        t = board.now + MS
        for _ in range(120):
            edges.append(t)
            board.mcu.heartbeat(at=t)
            t += rng.randrange(600_000, 1_400_001)
        board.run_ms(3)
        board.send(cmds.SetSpeed(speed=300).packet(board.id))
        since = board.now
        board.mcu.run_until(edges[-1])
        changes = pwm_changes(board.mcu, since)
        assert changes, "the duty never changed"
        first = bisect.bisect_right(edges, changes[0]) - 1
        window = edges[first: first + 61]      # 60 heartbeats from the first step on
        assert len(window) == 61
        per = changes_per_interval(window, changes)
        wrong = [(window[k + 1] - window[k], n) for k, n in enumerate(per) if n != 1]
        assert not wrong, (f"{len(wrong)} of {len(per)} heartbeat intervals without exactly "
                           f"one change of the duty (length ns, changes): {wrong[:12]}")
        assert board.var("hb_missed") == 0


# ------------------------------------------------------------------ (c) the navigation PIDs


@dataclass(frozen=True)
class Cycle:
    """One poll cycle: its poll request, and the wheel setpoints in force after it (the `S`
    packets dsODO sent before the next poll; a setpoint is sent only when it changed)."""

    poll_ns: int
    right: int
    left: int
    w_ns: tuple[int, ...]  # start of each setpoint (`S`) of this cycle

    @property
    def vel_des(self) -> int:
        """The mean speed: V_R = VelDes + dV, V_L = VelDes - dV."""
        return (self.right + self.left) // 2

    @property
    def delta_v(self) -> int:
        """The angle PID's output."""
        return (self.right - self.left) // 2


def cycles(bus: MotorBus) -> list[Cycle]:
    """Every complete poll cycle since the recording started."""
    polls = bus.packets("odo", POLL)
    setpoints = bus.packets("odo", SETPOINT)
    sp = {"1": 0, "2": 0}
    got = []
    for poll, nxt in zip(polls, polls[1:], strict=False):
        ws = [w for w in setpoints if poll.start_ns < w.start_ns < nxt.start_ns]
        twice = [i for i, n in Counter(w.id for w in ws).items() if n > 1]
        assert not twice, f"two setpoints to controller {twice} in the cycle at {poll.start_ns} ns"
        for w in ws:
            sp[w.id] = int.from_bytes(w.data, "big", signed=True)
        got.append(Cycle(poll.start_ns, sp[MC_IDS["mc1"]], sp[MC_IDS["mc2"]],
                         tuple(w.start_ns for w in ws)))
    return got


def changes(cs: list[Cycle], value) -> list[Cycle]:
    """The cycles whose value differs from the previous cycle's."""
    return [b for a, b in zip(cs, cs[1:], strict=False) if value(b) != value(a)]


def poll_periods(t0: int, t1: int) -> float:
    return (t1 - t0) / (POLL_MS * TICK_NS)


def test_dsodo_runs_the_angle_pid_every_10_ms(robot, bus):
    """A pivot to 90 degrees from a standstill (mode A, VelDes 0): the heading error shrinks
    as the robot turns, and each run of the angle PID sends new wheel setpoints (V_R = dV,
    V_L = -dV). They change in every poll cycle for a run of at least 20 cycles, their `S`
    packets 10 ms apart (tolerance SETPOINT_TOL_NS), and never twice in one
    cycle. An angle PID every 20 ms changes them in every other cycle at most."""
    since = robot.now_ns
    robot.send("set_heading", heading=90)
    robot.run_ms(1500)
    cs = [c for c in cycles(bus) if c.poll_ns >= since]
    turning = changes(cs, lambda c: c.delta_v)
    assert turning, "the angle PID never changed the setpoints"
    assert all(c.vel_des == 0 for c in cs), "a pivot: VelDes stays 0"
    run: list[Cycle] = []
    best: list[Cycle] = []
    for c in turning:                         # the longest run of changes in consecutive cycles
        if run and poll_periods(run[-1].poll_ns, c.poll_ns) > 1.5:
            run = []
        run.append(c)
        if len(run) > len(best):
            best = list(run)
    assert len(best) >= 20, (f"the angle PID's output changed in at most {len(best)} "
                             f"consecutive poll cycles; the first changes at polls "
                             f"{[round(poll_periods(since, c.poll_ns)) for c in turning[:20]]}")
    assert_periodic([c.w_ns[0] for c in best], ANGLE_PID_MS * TICK_NS, SETPOINT_TOL_NS,
                    "`S` setpoints of the angle PID")


@pytest.mark.parametrize("command,fields", [
    ("goto_xy", {"x": 800, "y": 0}),      # mode B
    ("go_distance", {"distance": 800}),   # mode C
])
def test_dsodo_runs_the_distance_pid_every_50_ms_in_modes_b_and_c(robot, bus, command, fields):
    """Towards a target 800 mm ahead the distance PID sets VelDes (the mean of the two wheel
    setpoints): it changes only every fifth poll cycle (a whole multiple of 50 ms between two
    changes, tolerance SETPOINT_TOL_NS), and in the approach, where VelDes follows the
    shrinking distance, at every run: at least 20 changes exactly 50 ms apart. The seed: "the
    Distance PID controls the robot's mean speed toward the target every 50 ms"."""
    since = robot.now_ns
    robot.send(command, **fields)
    robot.run_ms(4500)
    cs = [c for c in cycles(bus) if c.poll_ns >= since]
    moved = changes(cs, lambda c: c.vel_des)
    assert len(moved) >= 21, f"VelDes changed {len(moved)} times"
    period = DISTANCE_PID_MS * TICK_NS
    gaps = [b.w_ns[0] - a.w_ns[0] for a, b in zip(moved, moved[1:], strict=False)]
    off = [g for g in gaps
           if abs(g - round(g / period) * period) > SETPOINT_TOL_NS or g < period / 2]
    assert not off, (f"VelDes changed {len(off)} times (of {len(gaps)}) a time after the "
                     f"previous change that is not a multiple of {DISTANCE_PID_MS} ms (ms): "
                     f"{[round(g / MS, 3) for g in off[:12]]}")
    one_period = sum(1 for g in gaps if abs(g - period) <= SETPOINT_TOL_NS)
    assert one_period >= 20, (f"only {one_period} changes of VelDes one distance period "
                              f"apart; gaps (ms): {[round(g / MS, 3) for g in gaps]}")


# ------------------------------------------------------------------ (d) LED1


def led1_edges(node, since_ns: int = 0) -> list[tuple[int, str]]:
    return [(e.t_ns, e.value) for e in node.events
            if isinstance(e, PinChange) and e.pin == "led1" and e.t_ns >= since_ns]


def assert_blinks(edges: list[tuple[int, str]], what: str, periods: int) -> None:
    """edges from a falling one on: off 800 ms, on 200 ms, ... (tolerance half a tick: the LED
    is written at the 1 ms tick, late by an ISR or a main-loop pass of microseconds; a pattern
    wrong by a tick is 1 ms off)."""
    assert len(edges) >= 2 * periods, f"{what}: {len(edges)} LED1 edges, {edges}"
    assert [v for _, v in edges] == ["0", "1"] * (len(edges) // 2) + ["0"] * (len(edges) % 2), (
        f"{what}: LED1 edges {edges}")
    for (t0, v), (t1, _) in zip(edges, edges[1:], strict=False):
        want = LED1_OFF_MS if v == "0" else LED1_ON_MS
        assert abs((t1 - t0) - want * TICK_NS) < TICK_NS / 2, (
            f"{what}: LED1 {'off' if v == '0' else 'on'} for {(t1 - t0) / MS:.3f} ms from "
            f"{t0 / MS:.3f} ms, expected {want} ms")


def test_dspid_led1_is_steady_until_the_enable_then_blinks_200_ms_on_800_ms_off():
    with DsPid.start() as board:
        board.run_ms(500)
        assert led1_edges(board.mcu, 1) == [], "LED1 changed while waiting for the enable"
        assert board.pin("led1") == "1", "LED1 is on while waiting for the enable"
        enabled = board.now
        board.enable()
        board.run_ms(2300)
        edges = led1_edges(board.mcu, enabled)
        first_off = edges[0][0] - enabled
        assert LED1_ON_MS - 1 < first_off / MS <= LED1_ON_MS + 0.5, (
            f"LED1 went off {first_off / MS:.3f} ms after the enable, expected {LED1_ON_MS}")
        assert_blinks(edges, "dsPID", periods=2)


def test_dsodo_led1_is_steady_during_bring_up_then_blinks_200_ms_on_800_ms_off(robot, bus):
    robot.run_ms(2500)
    polls = bus.packets("odo", POLL)
    assert polls, "the controllers were never polled"
    run = polls[0].start_ns                   # the first poll: both controllers verified
    edges = led1_edges(robot.odo, 1)
    assert edges and edges[0][0] > run, f"LED1 changed during the bring-up: {edges}"
    # counted from the tick that found the bring-up done, the first poll's tick
    assert abs((edges[0][0] - run) / MS - LED1_ON_MS) <= 1.5, (
        f"LED1 went off {(edges[0][0] - run) / MS:.3f} ms after the bring-up")
    assert_blinks(edges, "dsODO", periods=2)
    for mc in MC_IDS:                          # and both controllers on the robot
        assert_blinks(led1_edges(robot.session.node(mc), 1), mc, periods=2)


def test_dsodo_led1_stays_steady_when_the_bring_up_fails():
    """dsODO alone with emulated controllers, one of them silent: three unanswered `R` leave
    the robot in MOTORS_FAILED, its controllers never verified, and LED1 never blinks."""
    with RobotDriver.start("robot_emulated") as r:
        r.session.emulator("mc2").mute()
        with pytest.raises(RobotError, match="could not bring"):
            r.wait_ready()
        r.run_ms(2500)
        assert r.odo.read_var("motors_state") == MOTORS_FAILED
        assert led1_edges(r.odo, 1) == [], "LED1 changed although the bring-up failed"
        assert r.odo.pins.get("led1") == "1"
