"""dsODO supervising its motor controllers, on the whole robot (fixtures/benches/robot.toml) in
virtual time (docs/dsodo.md "Supervising the controllers", "Watchdog"):

* a heartbeat gap of 8 ms (dsODO's TMR1 interrupt held) stops both controllers (-40, speed
  reference 0); dsODO sees their `stopped` bit in the next poll and sends the setpoints again,
  so the robot drives on within RECOVERY_MS of the heartbeat's return, and reports -40;
* an over-current trip of one controller is reported within one poll period and its reply
  (TRIP_REPORT_MS) and stops the robot; dsODO's setpoints (`S`) never re-arm it, and the one
  `W` that does goes when a navigation command of the main board re-arms it;
* a main loop that hangs with its interrupts running (2 s of hold_main) ends in a watchdog
  reset within the watchdog's period and one tick, and the robot stops; legitimate main-loop
  work meanwhile keeps the watchdog far from its period.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from hil.engine import link
from hil.engine.bench import Bench
from hil.robot.driver import MOTORS_RUN, RobotDriver
from protocol import BYTE_NS, Decoder, PacketEvent
from protocol.nodes import mc as cmds
from protocol.nodes import supervisor as sup_cmds

MS = 1_000_000
POLL_MS = 10
WATCHDOG_MS = 32            # firmware/dsodo/config_bits.c: 2 ms x 8 x 2
HEARTBEAT_LOST = -40
CURRENT_OVERLOAD = -30
SET_SPEED = cmds.SetSpeed.COMMAND.cmd            # `W`: re-arms an overload trip
SETPOINT = cmds.SetSpeedNoRearm.COMMAND.cmd      # `S`: dsODO's setpoints, never re-arm
HALT = cmds.Halt.COMMAND.cmd
POLL = cmds.ReadAllState.COMMAND.cmd

# The bounds tested (docs/dsodo.md "Supervising the controllers").
# A poll period, then the poll (a 5-byte request, two 14-byte replies), the two controllers'
# status reads (`e`, 5 + 7 bytes each) and the two setpoints (`S`, 7 bytes each): 10 ms + 71
# bytes of 173.6 us = 22.3 ms, and the tick's phase and the main loop's latency.
RECOVERY_MS = 25
# A poll period, then the request and both replies (the tripped controller may answer last).
TRIP_REPORT_MS = POLL_MS + (5 + 2 * 14) * BYTE_NS / MS + 1


class BusLog:
    """Every packet on the motor bus from now on: (start_ns, sender node, id, cmd, data)."""

    def __init__(self, robot: RobotDriver) -> None:
        self.robot = robot
        self.bytes: list[link.BusByte] = []
        robot.on_outputs(lambda out: self.bytes.extend(b for b in out.bytes
                                                        if b.bus != link.NO_BUS))

    def packets(self, node: str, cmd: str, since_ns: int = 0) -> list[tuple[int, str, bytes]]:
        index = self.robot.session.node(node).index
        sent = [b for b in self.bytes if b.node == index]
        got = []
        for ev in Decoder().feed(bytes(b.byte for b in sent)):
            if isinstance(ev, PacketEvent) and chr(ev.cmd) == cmd:
                t = sent[ev.offset].start_ns
                if t >= since_ns:
                    got.append((t, chr(ev.id), ev.data))
        return got


def to(bus: BusLog, mc_id: str, cmd: str, since_ns: int) -> list:
    """dsODO's packets of one command to one controller since since_ns."""
    return [p for p in bus.packets("odo", cmd, since_ns) if p[1] == mc_id]


def mcs(robot: RobotDriver):
    return robot.session.node("mc1"), robot.session.node("mc2")


# ------------------------------------------------------------------ a heartbeat gap


@pytest.mark.parametrize("phase_ms", [0, 2.5, 5, 7.5])
def test_a_heartbeat_gap_of_8_ms_stops_the_controllers_and_dsodo_restarts_them(phase_ms):
    with RobotDriver.start("robot") as robot:
        robot.wait_ready()
        robot.send("run_free", speed=300)
        robot.run_ms(1000 + phase_ms)
        both = mcs(robot)
        assert [mc.read_var("speed_ref") for mc in both] == [300, 300]
        missed = [mc.read_var("hb_missed") for mc in both]
        x0 = robot.truth()[0]
        t0 = robot.now_ns + 1 * MS
        robot.odo.hold_irq("T1", t0, t0 + 8 * MS)
        robot.run_ms(10)                          # the gap, and the heartbeat is back
        assert [mc.read_var("hb_missed") for mc in both] == [m + 1 for m in missed], \
            "both controllers lost the heartbeat"
        assert [mc.read_var("speed_ref") for mc in both] == [0, 0], "and stopped"
        back = None
        for _ in range(240):
            robot.run_ms(0.25)
            if [mc.read_var("speed_ref") for mc in both] == [300, 300]:
                back = (robot.now_ns - (t0 + 8 * MS)) / MS
                break
        assert back is not None, "dsODO never sent the setpoints again"
        print(f"setpoints back {back:.2f} ms after the heartbeat")
        assert back <= RECOVERY_MS
        robot.run_ms(700)
        assert robot.truth()[0] - x0 > 150, "the robot drives on (300 mm/s, ramping up again)"
        assert robot.status() == HEARTBEAT_LOST, "and dsODO reports what happened"
        assert [mc.read_var("status") for mc in both] == [0, 0], \
            "dsODO read the controllers' -40 (`e`)"
        assert [robot.odo.read_var(v) for v in ("mc1_stops", "mc2_stops")] == [1, 1]


# ------------------------------------------------------------------ an over-current trip


def overload_bench() -> Bench:
    """The robot with the left wheel's motor on the Photo 1 bench plant (a generator on its
    shaft, open circuit: it drives as the Rino wheel does) so a load step can brake it."""
    b = Bench.load("robot")
    return replace(b, plants=tuple(replace(p, params="bench", load_ohms=None) if p.node == "mc2"
                                   else p for p in b.plants))


@pytest.mark.parametrize("phase_ms", [0, 3.5, 7])
def test_an_overload_is_reported_within_a_poll_and_navigation_never_re_arms_it(phase_ms):
    with RobotDriver.start(overload_bench()) as robot:
        bus = BusLog(robot)
        robot.wait_ready()
        mc1, mc2 = mcs(robot)
        robot.send("goto_xy", x=3000, y=0)      # mode B: the angle PID changes `W` often
        robot.run_ms(1500 + phase_ms)
        robot.session.engine.queue(link.plant_fault(mc2.index, link.PLANT_LOAD,
                                                    robot.now_ns // MS + 1, 0, 0.5))
        for _ in range(4000):                   # 0.5 ohm: about 2.6 A, the guard trips
            robot.run_ms(0.25)
            if mc2.read_var("overload"):
                break
        assert mc2.read_var("overload") == 1, "the load did not trip the controller"
        tripped = robot.now_ns
        reported = None
        for _ in range(160):
            if robot.odo.read_var("status") == CURRENT_OVERLOAD:
                reported = (robot.now_ns - tripped) / MS
                break
            robot.run_ms(0.25)
        assert reported is not None, "dsODO did not report the trip"
        print(f"trip reported {reported:.2f} ms after it latched")
        assert reported <= TRIP_REPORT_MS
        since = robot.now_ns
        robot.run_ms(2000)                       # what would have re-armed it: new `W`s
        assert to(bus, "2", SET_SPEED, 0) == [], "no `W` at all until the re-arm"
        assert to(bus, "2", SETPOINT, since) == [], "no setpoint to the tripped controller"
        # even the setpoints sent between the trip and dsODO's report (`S`) left it tripped
        assert mc2.read_var("overload") == 1 and mc2.pins.get("hbridge") == "0", \
            "the controller stays tripped"
        assert [mc2.read_var(v) for v in ("speed_ref", "ramp_ref")] == [0, 0], \
            "the tripped controller stays stopped"
        assert mc1.read_var("speed_ref") == 0, "the other wheel stopped too"
        assert robot.odo.read_var("nav_mode") == 0, "the navigation stopped"
        x = robot.truth()[0]
        robot.run_ms(500)
        assert abs(robot.truth()[0] - x) < 2, "the robot stands"
        assert len(to(bus, "2", HALT, tripped)) == 1, "one `H` to the tripped controller"
        assert robot.odo.pins.get("led2") == "1"
        assert robot.status() == CURRENT_OVERLOAD
        robot.run_ms(5)
        assert robot.odo.pins.get("led2") == "1", "LED2 stays on while it is tripped"
        assert robot.odo.read_var("mc2_trips") == 1
        # the deliberate re-arm: a navigation command of the main board
        since = robot.now_ns
        robot.send("run_free", speed=100)
        robot.run_ms(100)
        assert len(to(bus, "2", SET_SPEED, since)) == 1, "one `W`: the re-arm"
        assert mc2.read_var("overload") == 0 and mc2.pins.get("hbridge") == "1"
        assert mc2.read_var("speed_ref") > 0 and mc1.read_var("speed_ref") > 0
        assert robot.odo.pins.get("led2") == "0"


# ------------------------------------------------------------------ the watchdog


def test_a_hung_main_loop_ends_in_a_watchdog_reset_and_the_robot_stops():
    with RobotDriver.start("robot") as robot:
        robot.wait_ready()
        both = mcs(robot)
        robot.send("run_free", speed=300)
        robot.run_ms(1000)
        missed = [mc.read_var("hb_missed") for mc in both]
        t0 = robot.now_ns
        robot.odo.hold_main(t0, t0 + 2000 * MS)   # interrupts run, the main loop does not
        robot.run_ms(WATCHDOG_MS + 5)
        resets = robot.odo.resets
        assert resets, "no watchdog reset"
        after = (resets[0].t_ns - t0) / MS
        print(f"watchdog reset {after:.2f} ms after the main loop hung")
        assert resets[0].cause == "wdt"
        # the last clear came at most one tick after the hang began (a pass under way ends)
        assert WATCHDOG_MS - 1 <= after <= WATCHDOG_MS + 1 + 0.5
        robot.run_ms(20)                           # the quiet heartbeat after the reset
        assert [mc.read_var("hb_missed") for mc in both] == [m + 1 for m in missed], \
            "the controllers missed the heartbeat after the reset"
        assert [mc.read_var("speed_ref") for mc in both] == [0, 0], "both controllers stopped"
        robot.run_ms(2500)
        x = robot.truth()[0]
        robot.run_ms(500)
        assert abs(robot.truth()[0] - x) < 2, "the robot stands"
        assert len(robot.odo.resets) == 1, "one reset: the main loop runs again"
        assert robot.odo.read_var("motors_state") == MOTORS_RUN
        assert [mc.read_var("speed_ref") for mc in both] == [0, 0]
        assert robot.status() == HEARTBEAT_LOST, "dsODO learnt that its controllers stopped"


def test_busy_main_loop_work_stays_far_from_the_watchdog_period():
    """The heaviest legitimate main-loop passes: a pivot, mode B, telemetry streaming, all 50
    map rows and every sequencer step sent back to back; the watchdog is cleared at least every few
    ticks and never expires."""
    with RobotDriver.start("robot") as robot:
        robot.wait_ready()
        robot.send("set_telemetry", mode=2)
        robot.send("set_heading", heading=90)
        robot.run_ms(1500)
        robot.send("goto_xy", x=600, y=300)
        for row in range(50):
            robot.send("read_map_row", row=row)
        steps = sup_cmds.SetStep.COMMAND.request[0].max + 1  # the index range: every step
        for i in range(steps):
            robot.send("set_step", index=i, primitive="W", p1=1000, p2=0)
        robot.run_ms(2000)
        longest = robot.odo.read_var("wdt_longest")
        print(f"longest run of ticks between two watchdog clears: {longest}")
        assert robot.odo.resets == []
        assert 1 <= longest <= 4, f"{longest} ms between clears (the period is {WATCHDOG_MS})"
