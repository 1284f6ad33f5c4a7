"""The whole robot on one clock (fixtures/benches/robot.toml): dsODO and two dsPID controllers
wired as on the board, the plants and the kinematics; the harness plays the main board on the
supervisor's telemetry port (docs/dsodo.md). Bounds: fixtures/limits/robot.toml."""

from __future__ import annotations

import math

import pytest

from hil.engine import link
from hil.report import Limits
from hil.robot.driver import SEQ_BLOCKED, SEQ_DONE, SUPERVISOR_ID, RobotDriver, Step
from hil.sim import link as v1
from protocol import supervisor
from protocol.packet import Packet

LIMITS = Limits.load()["robot"]
MC2 = 2  # the left wheel's controller, node index in robot.toml


@pytest.fixture
def robot():
    with RobotDriver.start("robot") as r:
        r.wait_ready()
        yield r


def distance(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def heading_error(a_deg: float, b_deg: float) -> float:
    return abs((a_deg - b_deg + 180.0) % 360.0 - 180.0)


def within(limit_name: str, value: float) -> None:
    limit = LIMITS[limit_name]
    assert limit.check(value), f"{limit_name} = {value:.3f} {limit.unit}, limits " \
                               f"{limit.describe()}: {limit.why}"


# ------------------------------------------------------------------ bring-up


def test_supervisor_assigns_ids_1_and_2_and_verifies_them_with_r(robot):
    assert robot.session.node("mc1").read_var("id") == ord("1")
    assert robot.session.node("mc2").read_var("id") == ord("2")
    assert robot.odo.read_var("mc1_ok") == 1 and robot.odo.read_var("mc2_ok") == 1
    assert robot.ask("read_version").version.startswith("dsODO")
    assert robot.status() == 0


def test_heartbeat_reaches_both_controllers_every_ms(robot):
    before = robot.session.node("mc1").read_var("hb_missed")
    robot.run_ms(200)
    assert robot.session.node("mc1").read_var("hb_missed") == before
    assert robot.session.node("mc1").read_var("hb_lost") == 0
    assert robot.session.node("mc2").read_var("hb_lost") == 0


# ------------------------------------------------------------------ odometry vs truth


def test_odometry_follows_the_truth_on_a_straight_line(robot):
    robot.send("go_distance", distance=1000)
    robot.run_ms(6000)
    odo, truth = robot.pose(), robot.truth()
    assert truth[0] == pytest.approx(1000, abs=15)
    within("straight_position", distance(odo, truth))


def test_a_pivot_turns_the_odometry_and_the_robot_alike(robot):
    robot.send("set_heading", heading=90)
    robot.run_ms(6000)
    odo, truth = robot.pose(), robot.truth()
    assert odo[2] == pytest.approx(90, abs=0.5)
    within("pivot_heading", heading_error(odo[2], truth[2]))
    assert math.hypot(truth[0], truth[1]) < 5, "a pivot stays in place"


def test_a_heading_beyond_the_catalogue_range_is_taken_modulo_360(robot):
    # 'O' and 'o' carry any int16 although the catalogue says -359..359: 4000 degrees is 11
    # turns and 40 degrees, and 4000 * 10 tenths fits neither the chip's 16-bit int nor int16
    robot.send_raw(Packet(SUPERVISOR_ID, "O", (4000).to_bytes(2, "big", signed=True)).encode())
    robot.run_ms(10)
    assert robot.odo.read_var("theta_des") == 400
    robot.send_raw(Packet(SUPERVISOR_ID, "o", (-4000).to_bytes(2, "big", signed=True)).encode())
    robot.run_ms(10)
    assert robot.odo.read_var("theta_des") == 0


def test_odometry_tracks_an_arc(robot):
    robot.send("run_free", speed=200)
    robot.run_ms(1000)
    robot.send("turn_by", delta=90)
    robot.run_ms(4000)
    robot.send("run_free", speed=0)
    robot.run_ms(800)
    odo, truth = robot.pose(), robot.truth()
    assert odo[2] == pytest.approx(90, abs=1.5)
    assert truth[1] > 300, "the robot went round a curve to the left"
    within("arc_position", distance(odo, truth))


# ------------------------------------------------------------------ navigation


def test_goto_xy_ends_at_the_target(robot):
    robot.send("goto_xy", x=1000, y=500)
    robot.wait_var("arrived", 0, 1, 15_000, "arrival at (1000, 500)")
    robot.run_ms(500)
    within("goto_xy", distance(robot.truth(), (1000, 500)))
    assert robot.odo.read_var("nav_mode") == 2


def test_polar_move_computes_its_target_once_and_reaches_it(robot):
    robot.send("set_heading", heading=45)
    robot.run_ms(3000)
    robot.send("go_distance", distance=800)
    robot.wait_var("arrived", 0, 1, 15_000, "arrival of D 800")
    robot.run_ms(500)
    target = (800 * math.cos(math.radians(45)), 800 * math.sin(math.radians(45)))
    within("polar", distance(robot.truth(), target))
    assert robot.odo.read_var("nav_mode") == 3


def test_mode_a_holds_its_heading_after_a_wheel_jolt(robot):
    robot.send("run_free", speed=250)
    robot.run_ms(1500)
    window = robot.now_ns // 1_000_000 + 1
    robot.session.engine.queue(link.plant_fault(MC2, 2, window, 0, 2000.0))  # encoder glitch
    robot.run_ms(100)
    jolted = robot.odo.read_var("theta_d10") / 10
    assert abs(jolted) > 1.0, "the jolt is seen as a heading change"
    robot.run_ms(1000)
    within("heading_hold", abs(robot.odo.read_var("theta_d10") / 10))
    assert robot.odo.read_var("nav_mode") == 1 and robot.odo.read_var("vel_des") == 250


# ------------------------------------------------------------------ map, obstacles, sequencer


def goto(robot, x: int, y: int) -> None:
    robot.send("goto_xy", x=x, y=y)
    robot.run_ms(100)
    robot.wait_var("arrived", 0, 1, 15_000, f"arrival at ({x}, {y})")


def turn_and_drive(robot, heading: int, mm: int) -> None:
    robot.send("set_heading", heading=heading)
    robot.run_ms(100)
    robot.wait_var("vel_des", 0, 0, 5_000, "stopped")
    robot.run_ms(4000)
    robot.send("go_distance", distance=mm)
    robot.run_ms(100)
    robot.wait_var("arrived", 0, 1, 15_000, f"arrival of D {mm}")


def test_the_map_counts_visits_and_marks_obstacles(robot):
    # into the middle of row 0 (y about 50 mm), then out to cell 7 and back to cell 0
    goto(robot, 50, 50)
    turn_and_drive(robot, 0, 700)
    turn_and_drive(robot, 180, 700)
    grid = robot.field_map()
    assert grid[0, 0] == 2, "the start cell: at the start and on the way back"
    assert list(grid[0, 1:7]) == [2] * 6, "cells passed out and back"
    assert grid[0, 7] == 1, "the far cell: entered once"
    assert grid[0, 20] == 0 and grid[25, 25] == 0, "cells never visited stay unknown"
    robot.place_obstacle(1000, 0, 80)
    robot.send("set_heading", heading=0)
    robot.run_ms(3000)
    robot.send("run_free", speed=200)
    robot.run_ms(4000)
    assert robot.odo.read_var("obstacle") == 1
    grid = robot.field_map()
    assert (grid == 11).sum() == 1, "the obstacle is on the map once"
    assert robot.odo.read_var("vel_des") == 0, "an obstacle ahead stops mode A"


def test_an_obstacle_overrides_the_sequencer_until_it_is_cleared(robot):
    robot.place_obstacle(1500, 0, 100)
    robot.load_sequence([Step("P", 3000, 0)])
    robot.send("start_sequence")
    robot.wait_var("seq_state", 0, SEQ_BLOCKED, 10_000, "the obstacle")
    robot.run_ms(2000)
    x, y, _ = robot.truth()
    within("obstacle_stop", 1500 - 100 - x)
    assert robot.odo.read_var("seq_state") == SEQ_BLOCKED
    robot.session.clear_obstacles()
    robot.wait_var("seq_state", 0, SEQ_DONE, 20_000, "the rest of the sequence")
    assert distance(robot.truth(), (3000, 0)) < 25


def test_a_sequence_of_primitives_runs_in_order(robot):
    robot.load_sequence([Step("S", 200), Step("W", 1000), Step("H"), Step("O", 90),
                         Step("D", 300), Step("T", 0, 0), Step("P", 0, 0)])
    robot.run_sequence(timeout_ms=30_000)
    assert distance(robot.truth(), (0, 0)) < 25
    assert robot.odo.read_var("seq_state") == SEQ_DONE


# ------------------------------------------------------------------ telemetry


@pytest.mark.parametrize("command,fields,check", [
    ("read_mean", {}, lambda r: r.idle <= 100 and r.x == 0),
    ("read_detail", {}, lambda r: r.pulses_r == 0 and r.pulses_l == 0),
    ("read_map_row", {"row": 0}, lambda r: r.row == 0 and r.cells[0] & 0x0F == 1),
    ("read_status", {}, lambda r: r.status == 0),
    ("read_version", {}, lambda r: r.version == "dsODO 1.0.0 dsPIC30F3013"),
    ("echo", {"payload": b"\x00hello\xff"}, lambda r: r.payload == b"\x00hello\xff"),
])
def test_every_reading_command_replies(robot, command, fields, check):
    reply = robot.ask(command, **fields)
    assert check(reply), reply


def test_continuous_telemetry_streams_a_record_every_100_ms(robot):
    robot.send("set_telemetry", mode=2)
    since = robot.now_ns
    robot.run_ms(1000)
    got = robot.packets("a", since)
    assert 9 <= len(got) <= 11
    robot.send("set_telemetry", mode=0)
    robot.run_ms(50)
    since = robot.now_ns
    robot.run_ms(500)
    assert robot.packets("a", since) == []


def test_constants_reach_the_controllers_and_the_supervisor(robot):
    robot.send("set_speed_gains", kp=1234, ki=56, kd=7)
    robot.send("set_kvel", kvel=123456)
    robot.send("set_angle_gains", kp=2000, ki=1, kd=2)
    robot.send("set_distance_gains", kp=9000, ki=3, kd=4)
    robot.run_ms(50)
    for mc in ("mc1", "mc2"):
        assert robot.session.node(mc).read_var("kp") == round(1234 * 32768 / 10000)  # Q15
        assert robot.session.node(mc).read_var("kvel") == 123456
    assert [robot.odo.read_var(v) for v in ("angle_kp", "angle_ki", "angle_kd")] == [2000, 1, 2]
    assert [robot.odo.read_var(v) for v in ("dist_kp", "dist_ki", "dist_kd")] == [9000, 3, 4]


def test_set_geometry_rescales_the_odometry(robot):
    # the odometry now believes each count is twice as far: it stops after half the way
    robot.send("set_geometry", axle=185200, ksp_r=2 * 5061455, ksp_l=2 * 5061455)
    robot.send("go_distance", distance=600)
    robot.wait_var("arrived", 0, 1, 10_000, "arrival")
    assert robot.truth()[0] == pytest.approx(300, abs=10)


def test_three_resets_in_a_row_restart_the_supervisor(robot):
    robot.send("run_free", speed=200)
    robot.run_ms(1000)
    robot.send("reset")
    robot.send("reset")
    robot.run_ms(20)
    assert robot.odo.read_var("vel_des") == 200, "two are not enough"
    robot.send("reset")
    robot.run_ms(20)
    # the RESET instruction: the supervisor started again in place, RCON.SWR set
    (reset,) = robot.odo.resets
    assert reset.cause == "swr" and reset.rcon & 0x0040
    assert robot.odo.read_var("vel_des") == 0
    x, y, _ = robot.pose()
    assert abs(x) < 30 and y == 0, "the pose starts again from 0 (the robot coasts a little)"
    assert robot.truth()[0] > 150


def test_a_reset_run_is_broken_by_any_other_command(robot):
    robot.send("run_free", speed=100)
    for cmd in ("reset", "reset", "read_status", "reset"):
        robot.send(cmd)
        robot.run_ms(10)
    assert robot.odo.read_var("vel_des") == 100


# ------------------------------------------------------------------ bad telemetry input


def corrupt(packet: bytes) -> bytes:
    return packet[:-1] + bytes([(packet[-1] + 1) & 0xFF])


@pytest.mark.parametrize("case,data,flags,code", [
    ("checksum", corrupt(supervisor.ReadStatus().encode(id="1")), None, -101),
    ("unknown command", b"@1Q\x01" + bytes([(0x40 + 0x31 + 0x51 + 1) & 0xFF]), None, -107),
    ("wrong length", b"@1S\x02\x05" + bytes([(0x40 + 0x31 + 0x53 + 2 + 5) & 0xFF]), None, -109),
    ("out of sequence", b"x", None, -105),
    ("framing", b"@", bytes([v1.FRAMING]), -103),
    ("length 0", b"@1A\x00", None, -108),
])
def test_bad_telemetry_input_latches_code_minus_100_and_lights_led2(robot, case, data, flags,
                                                                     code):
    robot.send_raw(data, flags)
    robot.run_ms(20)
    assert robot.odo.pins.get("led2") == "1", case
    assert robot.status() == code, case
    robot.run_ms(5)
    assert robot.odo.pins.get("led2") == "0", "e clears the status and LED2"


def test_an_unfinished_telemetry_packet_times_out(robot):
    robot.send_raw(b"@1A")
    robot.run_ms(20)
    assert robot.status() == -102


# ------------------------------------------------------------------ full buffers (docs/dsodo.md
#                                                                     "Memory budget")


def test_a_request_behind_a_long_reply_waits_for_room_and_is_answered(robot):
    # two map rows back to back: the second `$` (6 bytes, within the queue's 7) waits in the
    # receive queue until the ring has room for its reply again; nothing is dropped
    since = robot.now_ns
    robot.send_raw(supervisor.ReadMapRow(row=0).encode(id="1")
                   + supervisor.ReadMapRow(row=1).encode(id="1"))
    robot.run_ms(40)
    got = robot.packets(since_ns=since)
    assert [(chr(p.cmd), p.data[0]) for p in got] == [("$", 0), ("$", 1)]
    assert robot.status() == 0


def test_bytes_the_waiting_port_cannot_queue_are_lost_and_reported(robot):
    # while the `$` reply fills the ring, the next request (7 bytes) fills the 8-entry queue
    # and the 2 bytes after it find no room: lost, reported as -111 (queue overflow on UART2)
    # after the request queued before them, which runs
    robot.send_raw(supervisor.ReadMapRow(row=0).encode(id="1")
                   + supervisor.RunFree(speed=100).encode(id="1") + b"@1")
    robot.run_ms(30)
    assert robot.odo.read_var("vel_des") == 100
    assert robot.odo.pins.get("led2") == "1"
    assert robot.status() == -111


def test_an_echo_longer_than_a_port_keeps_is_a_buffer_overflow(robot):
    assert robot.ask("echo", payload=bytes(range(12))).payload == bytes(range(12))
    robot.send("echo", payload=bytes(range(13)))
    robot.run_ms(10)
    assert robot.packets("z", robot.now_ns - 10_000_000) == []
    assert robot.status() == -108
    robot.i2c_transfer(supervisor.Echo(payload=bytes(13)).encode(id="1"))
    robot.run_ms(5)
    assert robot.status() == -208


def test_an_i2c_reply_that_finds_the_last_one_unread_is_dropped_whole(robot):
    # the main board writes two requests without reading: the ring holds the first reply, the
    # second does not fit and is dropped; the reads get the first one whole, then idle bytes
    robot.i2c_transfer(supervisor.ReadVersion().encode(id="1"))
    robot.i2c_transfer(supervisor.ReadStatus().encode(id="1"))
    robot.run_ms(5)
    head, _ = robot.i2c_transfer(nread=4)
    rest, _ = robot.i2c_transfer(nread=head[3])
    assert head[:3] == b"@1R" and rest[:-1] == b"dsODO 1.0.0 dsPIC30F3013"
    data, _ = robot.i2c_transfer(nread=4)
    assert data == b"\x00" * 4


# ------------------------------------------------------------------ determinism


def run_scenario() -> tuple[bytes, bytes]:
    with RobotDriver.start("robot") as r:
        r.wait_ready()
        r.send("set_telemetry", mode=1)
        r.send("goto_xy", x=500, y=300)
        r.run_ms(3000)
        telemetry = b"".join(p.packet().encode() for p in r.packets())
        return telemetry, r.session.pose_bytes()


def test_the_whole_robot_is_deterministic():
    assert run_scenario() == run_scenario()


# ------------------------------------------------------------------ I2C, the main board


def test_the_main_board_speaks_the_same_protocol_over_i2c(robot):
    assert robot.i2c_ask("read_version").version == "dsODO 1.0.0 dsPIC30F3013"
    assert robot.i2c_ask("echo", payload=b"ping").payload == b"ping"
    assert robot.i2c_ask("go_distance", distance=300) is None
    robot.wait_var("arrived", 0, 1, 10_000, "arrival of D 300 sent over I2C")
    mean = robot.i2c_ask("read_mean")
    assert mean.x == pytest.approx(290, abs=15)
    assert robot.packets(since_ns=0) == [], "I2C replies do not go to telemetry"


def test_an_i2c_read_with_no_reply_pending_returns_idle_bytes(robot):
    data, stop = robot.i2c_transfer(nread=4)
    assert data == b"\x00" * 4 and not stop.flags & v1.I2C_NACK_ADDR


def test_another_i2c_address_is_not_acknowledged(robot):
    _, stop = robot.i2c_transfer(b"@1R\x01\xd4", address=0x23)
    assert stop.flags & v1.I2C_NACK_ADDR


def test_bad_i2c_input_latches_code_minus_200(robot):
    robot.i2c_transfer(corrupt(supervisor.ReadStatus().encode(id="1")))
    robot.run_ms(5)
    assert robot.odo.pins.get("led2") == "1"
    assert robot.status() == -201


# ------------------------------------------------------------------ robustness


UART2_CODES = {0} | {code - 100 for code in (-1, -2, -3, -4, -5, -7, -8, -9, -11)}


@pytest.mark.parametrize("seed", range(6))
def test_garbage_on_telemetry_never_stops_the_supervisor(seed):
    import random

    rng = random.Random(seed)
    with RobotDriver.start("robot") as robot:
        robot.wait_ready()
        robot.send("run_free", speed=150)
        for _ in range(20):
            if rng.random() < 0.5:
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
            else:  # a real packet with one byte changed
                packet = bytearray(supervisor.ReadMean().encode(id="1"))
                packet[rng.randrange(len(packet))] = rng.randrange(256)
                data = bytes(packet)
            robot.send_raw(data)
            robot.run_ms(rng.randrange(1, 15))
        robot.run_ms(20)  # quiet: an open packet times out
        assert robot.status() in UART2_CODES
        assert robot.ask("read_version").version.startswith("dsODO")
        assert robot.odo.read_var("vel_des") in (0, 150), "garbage may stop it, never drive it"
        assert robot.odo.read_var("mc_timeouts") == 0
