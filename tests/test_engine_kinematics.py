"""The robot on the engine (firmware/engine/kinematics.c, docs/engine.md "The robot"): two
dsPID controllers drive the Rino wheels through the supervisor emulator's `W`, and the
engine integrates the true pose of the robot those wheels carry, with the robot file's
actual geometry and noise; obstacles raise the obstacle sensor's pin.

The bench is fixtures/benches/robot_mc_only.toml: mc1 is the right wheel, mc2 the left one,
the sensor is on mc1's RB2 (an unused digital input: its level is read back from PORTB)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from hil.engine import link
from hil.engine.bench import Bench, BenchError, RobotParams
from hil.engine.process import EngineProcess, SimLinkError
from hil.engine.session import BenchSession
from hil.targets import make_target
from hil.targets.rig import Rig
from protocol.nodes import mc as cmds

pytestmark = pytest.mark.needs("bench", "plant")

MS = 1_000_000
BENCH = "robot_mc_only"
COUNTS_PER_TURN = 300 * 4 * 30  # Rino: 300 cpr, 4x decoding, 30:1


def _bench(**robot) -> Bench:
    """robot_mc_only with these [robot] keys changed."""
    b = Bench.load(BENCH)
    return Bench(**{**b.__dict__, "robot": replace(b.robot, **robot)})


class Robot:
    """The rig on a robot bench, with the engine session for the pose and the obstacles."""

    def __init__(self, bench: Bench, *, trace: bool = False) -> None:
        self.bench = bench
        self.rig = Rig(make_target("sim", bench=bench), plant="rino", trace=trace)
        self.rig.start()
        self.session: BenchSession = self.rig.target.session
        self.right, self.left = self.rig.mcs

    def both(self, mm_s: int) -> None:
        """The same `W` to both controllers at once (broadcast ID '0'): the same bytes at the
        same ns, so identical controllers turn identical wheels."""
        self.rig.broadcast(cmds.SetSpeed(speed=mm_s))

    def each(self, left_mm_s: int, right_mm_s: int) -> None:
        """A `W` to each controller, back to back on the wire."""
        bus = self.rig.bus
        bus.submit(cmds.SetSpeed(speed=right_mm_s).packet(self.right.id))
        last = bus.submit(cmds.SetSpeed(speed=left_mm_s).packet(self.left.id))
        self.rig.wait(last, timeout_ms=100, what="W to both")
        self.rig.run_ms(1)

    def run_ms(self, ms: int) -> link.Pose:
        """Run and return the pose at the end."""
        self.rig.run_ms(ms)
        return self.session.pose()

    def sensor_pin(self) -> int:
        """mc1's RB2 as its firmware would read it."""
        return self.rig.target.read_sfr(0, "PORTB.RB2")

    def close(self) -> None:
        self.rig.close()


@pytest.fixture
def robot_factory():
    made: list[Robot] = []

    def make(bench: Bench | None = None, **kw) -> Robot:
        r = Robot(bench or Bench.load(BENCH), **kw)
        made.append(r)
        return r

    yield make
    for r in made:
        r.close()


# ------------------------------------------------------------------ motion


def test_equal_speeds_drive_straight_along_x_at_the_commanded_speed(robot_factory):
    r = robot_factory()
    start = r.session.pose()
    assert (start.x_mm, start.y_mm, start.theta_rad) == (0.0, 0.0, 0.0)
    r.both(200)
    p1 = r.run_ms(1000)  # the ramp is over well before
    p2 = r.run_ms(1000)
    # Identical controllers, identical plants, the same bytes at the same ns: the wheels turn
    # bit for bit alike, and the actual geometry is the nominal one: exactly straight.
    assert p2.y_mm == 0.0 and p2.theta_rad == 0.0
    assert p2.s_left_mm == p2.s_right_mm == p2.x_mm
    speed = (p2.x_mm - p1.x_mm) / ((p2.t_ns - p1.t_ns) / 1e9)
    assert speed == pytest.approx(200, rel=0.02)
    recs = r.session.poses
    assert [q.t_ns for q in recs[:3]] == [0, 10 * MS, 20 * MS]  # record_ms = 10, on the grid
    assert all(q.t_ns % (10 * MS) == 0 for q in recs)
    xs = [q.x_mm for q in recs]
    assert xs == sorted(xs) and xs[-1] > 360


def test_opposite_speeds_pivot_in_place(robot_factory):
    r = robot_factory()
    r.each(-150, 150)  # left back, right forward: counter-clockwise
    p1 = r.run_ms(1000)
    p2 = r.run_ms(1000)
    assert p2.theta_rad > 2.5  # 150 mm/s on a 92.6 mm radius: 1.6 rad/s
    turn_rate = (p2.theta_rad - p1.theta_rad) / ((p2.t_ns - p1.t_ns) / 1e9)
    assert turn_rate == pytest.approx(2 * 150 / 185.2, rel=0.02)
    # The centre only moved while the second W was on its way (a ms of one wheel alone).
    assert math.hypot(p2.x_mm, p2.y_mm) < 1.0
    assert math.hypot(p2.x_mm - p1.x_mm, p2.y_mm - p1.y_mm) < 0.05
    assert p2.theta_rad == pytest.approx((p2.s_right_mm - p2.s_left_mm) / 185.2, rel=1e-12)


def test_a_bigger_right_wheel_curves_left_on_the_predicted_circle(robot_factory):
    r = robot_factory(_bench(wheel_diameter_left_mm=57.8, wheel_diameter_right_mm=58.2))
    r.both(200)
    p = r.run_ms(3000)
    assert p.y_mm > 0 and p.theta_rad > 0
    # Both wheels turn the same angle (the plants know nothing of the actual diameters), so
    # the robot drives an arc of radius b (dL + dR) / (2 (dR - dL)) about (0, R).
    radius = 185.2 * (57.8 + 58.2) / (2 * (58.2 - 57.8))
    assert math.hypot(p.x_mm, p.y_mm - radius) == pytest.approx(radius, rel=1e-9)
    assert p.theta_rad == pytest.approx(math.atan2(p.x_mm, radius - p.y_mm), rel=1e-9)
    assert p.s_right_mm / p.s_left_mm == pytest.approx(58.2 / 57.8, rel=1e-12)
    # The mirror image curves right.
    m = robot_factory(_bench(wheel_diameter_left_mm=58.2, wheel_diameter_right_mm=57.8))
    m.both(200)
    q = m.run_ms(3000)
    assert q.y_mm == pytest.approx(-p.y_mm, rel=1e-12)
    assert q.theta_rad == pytest.approx(-p.theta_rad, rel=1e-12)


def test_a_wider_actual_wheelbase_turns_less_than_the_firmware_believes(robot_factory):
    r = robot_factory(_bench(wheelbase_mm=188.0))
    r.each(-150, 150)
    p = r.run_ms(2000)
    # The wheels' travel is the nominal one (nominal diameters): the firmware's odometry
    # would turn (sR - sL) / 185.2, the robot turns (sR - sL) / 188.
    believed = (p.s_right_mm - p.s_left_mm) / 185.2
    assert p.theta_rad == pytest.approx(believed * 185.2 / 188.0, rel=1e-12)
    assert p.theta_rad < believed - 0.04


def test_the_pose_is_the_exact_integral_of_the_plants_wheel_rotations(robot_factory):
    # A Python evaluation of kinematics.c's expressions, in the same order, from the plant
    # steps the engine reports (the state after each 1 ms step): every record agrees bit for
    # bit, on a curve with both systematic errors.
    r = robot_factory(_bench(params="rino_umbmark", slip_sigma=0.0, floor_sigma_mm=0.0,
                             record_ms=1), trace=True)
    r.each(120, 180)
    r.run_ms(1500)
    params = r.bench.robot.resolved()
    left, right = r.bench.node_index("mc2"), r.bench.node_index("mc1")
    steps: dict[int, dict[int, link.PlantStep]] = {}
    for st in r.rig.plant_steps:
        steps.setdefault(st.t_ns, {})[st.node] = st
    poses = {q.t_ns: q for q in r.session.poses}
    assert len(poses) > 1500

    def travel(dcounts: float, d: float) -> float:
        return dcounts / float(COUNTS_PER_TURN) * (2.0 * math.pi) * (d / 2.0)

    x = y = th = 0.0
    cl = cr = 0.0
    compared = 0
    for t in sorted(steps):
        if t in poses:
            q = poses[t]
            assert (q.x_mm, q.y_mm, q.theta_rad) == (x, y, th), f"t = {t / MS} ms"
            compared += 1
        sl, sr = steps[t][left], steps[t][right]
        dl = travel(sl.position_counts - cl, params.wheel_diameter_left_mm)
        dr = travel(sr.position_counts - cr, params.wheel_diameter_right_mm)
        cl, cr = sl.position_counts, sr.position_counts
        ds, dth = (dl + dr) / 2.0, (dr - dl) / params.wheelbase_mm
        h = dth / 2.0
        sinc = 1.0 - h * h / 6.0 if abs(h) < 1e-4 else math.sin(h) / h
        x += ds * sinc * math.cos(th + h)
        y += ds * sinc * math.sin(th + h)
        th += dth
    assert compared == len(poses)
    assert th > 0.3  # it did curve


# ------------------------------------------------------------------ noise


def _noisy_stream(seed: int, quantum_ns: int = 0) -> bytes:
    b = _bench(params="rino_umbmark", seed=seed, record_ms=1)
    r = Robot(Bench(**{**b.__dict__, "quantum_ns": quantum_ns}))
    try:
        r.both(200)
        r.rig.run_ms(1000)
        return r.session.pose_bytes()
    finally:
        r.close()


def test_the_same_seed_gives_a_byte_identical_pose_stream_and_another_seed_does_not():
    a, b, c = _noisy_stream(7), _noisy_stream(7), _noisy_stream(8)
    assert len(a) == len(c) > 1000 * link.POSE_REC.size
    assert a == b
    assert a != c
    pa, pc = link.unpack_poses(a), link.unpack_poses(c)
    assert [q.t_ns for q in pa] == [q.t_ns for q in pc]
    # The systematic errors dominate: both curve left by about the same; the noise differs.
    assert pa[-1].y_mm > 0 and pc[-1].y_mm > 0
    assert pa[-1].x_mm != pc[-1].x_mm
    assert pa[-1].x_mm == pytest.approx(pc[-1].x_mm, abs=1.0)


def test_the_pose_stream_does_not_depend_on_the_quantum():
    assert _noisy_stream(3, 25_000) == _noisy_stream(3, 125_000)


def test_zero_noise_leaves_the_seed_without_effect(robot_factory):
    def stream(seed: int) -> bytes:
        r = robot_factory(_bench(seed=seed, record_ms=1))
        r.both(200)
        r.rig.run_ms(500)
        return r.session.pose_bytes()

    assert stream(1) == stream(2)


# ------------------------------------------------------------------ obstacles


def test_an_obstacle_ahead_raises_the_sensor_pin_and_clearing_lowers_it(robot_factory):
    r = robot_factory(_bench(record_ms=1))
    assert r.sensor_pin() == 0
    r.session.place_obstacle(1000.0, 0.0, 30.0)
    r.both(200)
    r.rig.run_ms(3500)
    # The sector (apex 90 mm ahead of the centre, 300 mm long) touches the circle when the
    # centre is at 1000 - 30 - 300 - 90 = 580 mm.
    seen = [q for q in r.session.poses if q.sensor]
    assert seen and seen[0].x_mm >= 580.0
    before = [q for q in r.session.poses if q.t_ns < seen[0].t_ns]
    assert before[-1].x_mm < 580.0 and not before[-1].sensor
    assert r.sensor_pin() == 1
    notes = [(t, text) for t, _node, text in r.rig.notes if "obstacle sensor" in text]
    assert notes == [(seen[0].t_ns, "obstacle sensor high")]  # the edge at that window's start
    r.session.clear_obstacles()
    r.rig.run_ms(2)
    assert r.sensor_pin() == 0
    assert r.session.poses[-1].sensor == 0 and r.session.pose().sensor == 0
    assert r.session.obstacles == []


def test_an_obstacle_beside_the_path_is_not_seen(robot_factory):
    r = robot_factory()
    r.session.place_obstacle(800.0, 200.0, 50.0)  # 15 deg either side: 200 mm off is outside
    r.session.place_obstacle(-400.0, 0.0, 50.0)  # behind
    r.both(200)
    p = r.run_ms(4500)
    assert p.x_mm > 800
    assert not any(q.sensor for q in r.session.poses)
    assert r.sensor_pin() == 0


# ------------------------------------------------------------------ descriptions and errors


def test_the_robot_files_state_nominal_and_actual():
    rino, umb = RobotParams.load("rino"), RobotParams.load("rino_umbmark")
    assert (rino.nominal_wheel_diameter_mm, rino.nominal_wheelbase_mm) == (58.0, 185.2)
    assert (rino.wheel_diameter_left_mm, rino.wheel_diameter_right_mm,
            rino.wheelbase_mm) == (58.0, 58.0, 185.2)
    assert rino.slip_sigma == rino.floor_sigma_mm == 0.0
    assert (umb.nominal_wheel_diameter_mm, umb.nominal_wheelbase_mm) == (58.0, 185.2)
    assert (umb.wheel_diameter_left_mm, umb.wheel_diameter_right_mm,
            umb.wheelbase_mm) == (57.8, 58.2, 188.0)
    assert 0 < umb.slip_sigma <= 0.005 and 0 < umb.floor_sigma_mm < 0.05


def _bench_file(tmp_path, robot_table: str, plants=("mc1", "mc2")) -> object:
    text = Bench.load(BENCH).path.read_text()
    head = text[: text.index("[[plant]]")]
    for n in plants:
        head += f'[[plant]]\nnode = "{n}"\nparams = "rino"\n\n'
    path = tmp_path / "b.toml"
    path.write_text(head + "[robot]\n" + robot_table)
    return path


def test_robot_tables_are_checked_like_the_others(tmp_path):
    with pytest.raises(BenchError, match=r"unknown key 'wheelbase' \(did you mean "
                                         r"'wheelbase_mm'\?\)"):
        Bench.load(_bench_file(tmp_path, 'left = "mc2"\nright = "mc1"\nwheelbase = 188\n'))
    with pytest.raises(BenchError, match="slip_sigma = 'big': expected float"):
        Bench.load(_bench_file(tmp_path, 'left = "mc2"\nright = "mc1"\nslip_sigma = "big"\n'))
    with pytest.raises(BenchError, match=r"start: expected \[x mm, y mm, theta deg\], got \[1, "):
        Bench.load(_bench_file(tmp_path, 'left = "mc2"\nright = "mc1"\nstart = [1, 2]\n'))
    with pytest.raises(BenchError, match="left = 'mc2': that node has no \\[\\[plant\\]\\]"):
        Bench.load(_bench_file(tmp_path, 'left = "mc2"\nright = "mc1"\n', plants=("mc1",)))
    with pytest.raises(BenchError, match="no node 'mc3'"):
        Bench.load(_bench_file(tmp_path, 'left = "mc3"\nright = "mc1"\n'))
    with pytest.raises(BenchError, match="same node"):
        Bench.load(_bench_file(tmp_path, 'left = "mc1"\nright = "mc1"\n'))
    with pytest.raises(BenchError, match="wheelbase_mm = -1.0: must be a positive number"):
        Bench.load(_bench_file(tmp_path, 'left = "mc2"\nright = "mc1"\nwheelbase_mm = -1\n'))
    with pytest.raises(BenchError, match="sensor = 'mc1': write node.pin"):
        Bench.load(_bench_file(tmp_path, 'left = "mc2"\nright = "mc1"\nsensor = "mc1"\n'))
    with pytest.raises(BenchError, match="no robot 'nosuch'.*known robots: rino, rino_umbmark"):
        Bench.load(_bench_file(tmp_path, 'left = "mc2"\nright = "mc1"\nparams = "nosuch"\n'))


def test_a_robot_file_is_checked_and_must_agree_with_the_plants(tmp_path):
    bad = tmp_path / "r.toml"
    bad.write_text("[nominal]\nwheel_diameter_mm = 58.0\nwheelbase_mm = 185.2\n"
                   "[actual]\nwheel_diameter_left_mm = 58.0\nwheel_diameter_right_mm = 58.0\n"
                   "wheelbase_mm = 185.2\n[noise]\nslip_sigm = 0.1\n")
    with pytest.raises(BenchError, match=r"\[noise\]: unknown key 'slip_sigm' \(did you mean "
                                         r"'slip_sigma'\?\)"):
        RobotParams.load(bad)
    partial = tmp_path / "partial.toml"
    partial.write_text("[nominal]\nwheel_diameter_mm = 58.0\nwheelbase_mm = 185.2\n"
                       "[actual]\nwheel_diameter_left_mm = 58.0\nwheel_diameter_right_mm = 58.2\n")
    with pytest.raises(BenchError, match=r"\[actual\] needs wheelbase_mm"):
        RobotParams.load(partial)
    other = tmp_path / "big.toml"
    other.write_text("[nominal]\nwheel_diameter_mm = 60.0\nwheelbase_mm = 185.2\n"
                     "[actual]\nwheel_diameter_left_mm = 60.0\nwheel_diameter_right_mm = 60.0\n"
                     "wheelbase_mm = 185.2\n")
    with pytest.raises(BenchError, match="believes in a 60.0 mm wheel, the plant of mc2"):
        _bench(params=str(other)).check()


def test_the_engine_refuses_a_robot_on_a_node_without_a_plant():
    eng = EngineProcess.spawn()
    try:
        eng.add_node("a", "dspid")
        eng.add_node("b", "dspid")
        eng.queue(link.robot(0, 1, wheel_diameter_left_mm=58, wheel_diameter_right_mm=58,
                             wheelbase_mm=185.2, slip_sigma=0, floor_sigma_mm=0, seed=0,
                             record_ms=10, start=(0, 0, 0)))
        with pytest.raises(SimLinkError, match="ROBOT: a \\(the left wheel\\) has no plant"):
            eng.start()
    finally:
        eng.kill()


def test_the_engine_refuses_bad_robot_values_and_obstacles():
    b = Bench.load(BENCH)
    eng = EngineProcess.spawn()
    try:
        for spec in b.nodes:
            eng.add_node(spec.name, spec.firmware)
        from hil.engine.session import _wire

        _wire(Bench(**{**b.__dict__, "robot": None}), eng)
        common = dict(wheel_diameter_right_mm=58, wheelbase_mm=185.2, slip_sigma=0,
                      floor_sigma_mm=0, seed=0, record_ms=10, start=(0, 0, 0))
        eng.queue(link.robot(1, 0, wheel_diameter_left_mm=0.0, **common))
        with pytest.raises(SimLinkError, match="wheel diameter left \\(mm\\) = 0: must be"):
            eng.exchange(link.pose_query(), link.POSE_INFO)
        eng.queue(link.obstacle_add(1, 2, 3))
        with pytest.raises(SimLinkError, match="OBSTACLE: the bench has no robot"):
            eng.exchange(link.pose_query(), link.POSE_INFO)
        eng.queue(link.robot(1, 0, wheel_diameter_left_mm=58, sensor_node=0,
                             sensor_pin="nosuch", sensor_range_mm=300,
                             sensor_half_angle_rad=0.2, **common))
        with pytest.raises(SimLinkError, match="mc1: no pin nosuch"):
            eng.exchange(link.pose_query(), link.POSE_INFO)
        eng.queue(link.robot(1, 0, wheel_diameter_left_mm=58, sensor_node=0, sensor_pin="RB2",
                             sensor_range_mm=300, sensor_half_angle_rad=0.2,
                             **{**common, "start": (10.0, 20.0, 0.5)}))
        pose, _ = eng.exchange(link.pose_query(), link.POSE_INFO)  # before START: the start
        assert (pose.t_ns, pose.x_mm, pose.y_mm, pose.theta_rad) == (0, 10, 20, 0.5)
        assert pose.has_sensor == 1
        eng.queue(link.obstacle_add(1, 2, -3))
        with pytest.raises(SimLinkError, match="OBSTACLE: x = 1, y = 2, r = -3"):
            eng.exchange(link.pose_query(), link.POSE_INFO)
        eng.queue(link.robot(1, 0, wheel_diameter_left_mm=58, **common))
        with pytest.raises(SimLinkError, match="ROBOT: the bench has a robot already"):
            eng.exchange(link.pose_query(), link.POSE_INFO)
        eng.start()
    finally:
        eng.kill()


def test_a_bench_without_a_robot_has_no_pose():
    with BenchSession.start(Bench.load("motor_bus")) as s:
        with pytest.raises(BenchError, match="has no \\[robot\\]"):
            s.pose()
        with pytest.raises(BenchError, match="has no \\[robot\\]"):
            s.place_obstacle(1, 2, 3)
        assert s.run_for(5 * MS).poses == []
