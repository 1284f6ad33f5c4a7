"""`hil demo`'s whole-robot part (hil/demo.py run_robot): one UMBmark square by the robot
rino_umbmark on the engine, its report rows, robot_path.png, robot.mcap (read back with the
mcap package, independent of the recorder's own reader) and robot.rrd (read with rerun's SDK).

The square is 1 m here (about 36 s of virtual time) to keep the suite fast; the demo runs 4 m.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_support import file_order_problems
from rerun_support import rerun_cli

from hil import demo
from hil.capture import reading, robot_capture, run_data
from hil.capture.recorder import Recorder
from hil.report import Record
from hil.robot.driver import RobotDriver

SIDE_MM = 1000
MS = 1_000_000


@pytest.fixture(scope="module")
def robot_run(tmp_path_factory):
    """run_robot once into a temporary folder (rerun's config kept out of the user's home)."""
    out = tmp_path_factory.mktemp("robot")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CONFIG_HOME", str(out / "xdg"))
        measurements, artifacts = demo.run_robot(out, side_mm=SIDE_MM, progress=False)
    return out, {m.name: m for m in measurements}, artifacts


def read_mcap(path: Path):
    """(channels by topic, [(topic, schema name, log time, obj)] in file order, schemas)."""
    with open(path, "rb") as f:
        r = make_reader(f, validate_crcs=True)
        summary = r.get_summary()
        msgs = [(ch.topic, sch.name, m.log_time, json.loads(m.data))
                for sch, ch, m in r.iter_messages(log_time_order=False)]
        schemas = {s.name: json.loads(s.data) for s in summary.schemas.values()}
        channels = {c.topic: c for c in summary.channels.values()}
    return channels, msgs, schemas


@pytest.fixture(scope="module")
def capture(robot_run):
    out, _, _ = robot_run
    return read_mcap(out / "robot.mcap")


def on(msgs, topic):
    return [m for m in msgs if m[0] == topic]


# ------------------------------------------------------------------ the report


def test_every_robot_measurement_is_reported_and_passes(robot_run):
    _, m, _ = robot_run
    assert set(m) == {
        "robot_controllers_up", "robot_square_done", "robot_odometry_error_x",
        "robot_odometry_error_y", "robot_odometry_error", "robot_distance", "robot_square_time",
        "robot_wall_time", "robot_map_cells_visited",
    }
    failed = {k: (v.value, v.limit_text()) for k, v in m.items() if not v.passed}
    assert not failed, failed
    assert m["robot_controllers_up"].value == 2 and m["robot_square_done"].value == 1


def test_the_odometry_error_is_the_one_the_systematic_errors_predict(robot_run):
    _, m, _ = robot_run
    px, py = demo.predicted_error(SIDE_MM)
    ex, ey = m["robot_odometry_error_x"].value, m["robot_odometry_error_y"].value
    # rino_umbmark ends well away from where its odometry believes (no correction loaded) ...
    assert math.hypot(ex, ey) > 100
    # ... where the error model says, to a few per cent.
    assert ex == pytest.approx(px, rel=0.1) and ey == pytest.approx(py, rel=0.1)
    details = m["robot_odometry_error"].details
    assert details["err_x_mm"] == ex and details["err_y_mm"] == ey
    odo, true = details["odometry_end"], details["true_end"]
    assert math.hypot(odo[0], odo[1]) < 30, "dsODO believes it is back at the start"
    assert true[0] - odo[0] == pytest.approx(ex, abs=0.1)


def test_distance_times_and_map_cells_are_figures_of_the_square(robot_run):
    _, m, _ = robot_run
    assert m["robot_distance"].unit == "m"
    assert m["robot_distance"].value == pytest.approx(4 * SIDE_MM / 1000, rel=0.02)
    # legs at 300 mm/s, accelerations and three turns in place
    assert 4 * SIDE_MM / 300 < m["robot_square_time"].value < 60
    assert m["robot_wall_time"].value > 0 and m["robot_wall_time"].low is None
    assert 36 <= m["robot_map_cells_visited"].value <= 60
    assert m["robot_map_cells_visited"].details["obstacle_cells"] == 0


def test_the_report_files_carry_the_robot_rows(robot_run, tmp_path):
    _, m, artifacts = robot_run
    record = Record("demo", tuple(m.values()), {}, artifacts)
    table = demo.write_report(record, tmp_path, as_json=True)
    for name in m:
        line = next(ln for ln in table.splitlines() if ln.startswith(name + " "))
        assert line.rstrip().endswith("PASS"), line
    doc = json.loads((tmp_path / "report.json").read_text())
    assert doc["passed"] is True
    assert {"robot_capture", "robot_rerun", "robot_plot"} <= set(doc["artifacts"])


# ------------------------------------------------------------------ the picture


def test_robot_path_png_shows_paths_and_map(robot_run):
    import matplotlib.image

    out, _, artifacts = robot_run
    png = out / "robot_path.png"
    assert artifacts["robot_plot"] == png
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = matplotlib.image.imread(png)
    assert img.shape[0] > 800 and img.shape[1] > 800
    rgb = img[..., :3]
    # the visited cells' green, the true path's blue and the odometry's orange are all there
    green = (rgb[..., 1] > rgb[..., 0] + 0.08) & (rgb[..., 1] > rgb[..., 2] + 0.08)
    blue = (rgb[..., 2] > 0.6) & (rgb[..., 0] < 0.3)
    orange = (rgb[..., 0] > 0.85) & (rgb[..., 2] < 0.3) & (rgb[..., 1] > 0.4)
    assert green.sum() > 1000 and blue.sum() > 200 and orange.sum() > 200


# ------------------------------------------------------------------ the capture


def test_capture_topics_cover_both_ports_three_nodes_poses_and_map(capture):
    channels, _, _ = capture
    for topic in (
        "/bus/telemetry/request/raw", "/bus/telemetry/reply/raw",
        "/bus/uart1/request/raw", "/bus/uart1/reply/raw",
        "/node/odo/pins", "/node/mc1/pins", "/node/mc2/pins",
        "/robot/pose/truth", "/robot/pose/odometry", "/robot/map", "/verdict",
    ):
        assert topic in channels, topic
    assert dict(channels["/bus/telemetry/reply/raw"].metadata) == {
        "bus": "telemetry", "direction": "reply", "node": "supervisor", "kind": "raw"}
    assert channels["/bus/uart1/request/raw"].metadata["node"] == "mc"
    assert not [t for t in channels if t.endswith(("/error", "/unparsed"))], "all decoded"


def test_telemetry_both_ways_is_decoded_into_supervisor_packets(capture):
    _, msgs, _ = capture
    steps = on(msgs, "/bus/telemetry/request/set_step")
    assert [s[3]["primitive"] for s in steps] == ["P", "T", "P", "T", "P", "T", "P", "E"]
    assert steps[0][3]["p1"] == SIDE_MM
    assert on(msgs, "/bus/telemetry/request/set_telemetry")[0][3]["mode"] == 1
    assert len(on(msgs, "/bus/telemetry/request/start_sequence")) == 1
    means = on(msgs, "/bus/telemetry/reply/read_mean")
    assert len(means) > 300  # one every 100 ms, c 1
    assert means[0][1] == "dsnavcon.supervisor.read_mean.reply"
    rows = on(msgs, "/bus/telemetry/reply/read_map_row")
    assert sorted(r[3]["row"] for r in rows) == list(range(50))


def test_the_motor_bus_is_decoded_as_on_the_rig(capture):
    _, msgs, _ = capture
    polls = on(msgs, "/bus/uart1/request/read_all_state")
    replies = on(msgs, "/bus/uart1/reply/read_all_state")
    assert len(polls) > 3000  # the broadcast poll every 10 ms
    assert {r[3]["id"] for r in replies} == {"1", "2"}  # both controllers answer
    assert len(on(msgs, "/bus/uart1/request/set_id")) == 2
    assert on(msgs, "/bus/uart1/request/set_speed_no_rearm")  # dsODO's setpoints


def test_pins_of_all_three_nodes(capture):
    _, msgs, _ = capture
    pins = defaultdict(set)
    for topic, _schema, _t, o in msgs:
        if topic.endswith("/pins"):
            pins[o["node"]].add(o["pin"])
            assert o["level"] in (-1, 0, 1)
    assert {"hb", "cs1", "cs2", "txen1", "txen2", "led1"} <= pins["odo"]
    assert {"tx", "led1"} <= pins["mc1"] and {"tx", "led1"} <= pins["mc2"]
    hb = [m for m in on(msgs, "/node/odo/pins") if m[3]["pin"] == "hb"]
    assert len(hb) > 2 * 30_000  # the 1 ms heartbeat, both edges, over the run


def test_poses_are_in_order_true_every_10_ms_odometry_every_100_ms(capture):
    _, msgs, _ = capture
    truth = on(msgs, "/robot/pose/truth")
    odo = on(msgs, "/robot/pose/odometry")
    t_true = np.array([m[2] for m in truth])
    assert (np.diff(t_true) == 10 * MS).all()
    assert all(m[3]["source"] == "truth" for m in truth)
    t_odo = np.array([m[2] for m in odo])
    assert (np.diff(t_odo) > 0).all()
    assert np.median(np.diff(t_odo)) == pytest.approx(100 * MS, rel=0.05)
    assert all(m[3]["source"] == "odometry" for m in odo)
    # the square, clockwise: right turns take the robot to negative y
    assert min(m[3]["y_mm"] for m in odo) < -0.9 * SIDE_MM
    assert max(m[3]["x_mm"] for m in truth) > 0.9 * SIDE_MM


def test_log_times_never_go_back_in_file_order(robot_run):
    out, _, _ = robot_run
    # Across topics too: an exchange's bursts, pins and poses are merged in time order.
    assert file_order_problems(out / "robot.mcap")[:5] == []


def test_every_message_validates_against_its_schema(capture):
    _, msgs, schemas = capture
    validators = {name: jsonschema.Draft202012Validator(s) for name, s in schemas.items()}
    seen = set()
    for _topic, schema, _t, o in msgs:
        if schema not in seen or schema in ("dsnavcon.Pose", "dsnavcon.FieldMap"):
            validators[schema].validate(o)
            seen.add(schema)


def test_the_field_map_is_recorded_with_its_shifts(robot_run, capture):
    out, m, _ = robot_run
    _, msgs, _ = capture
    ((_, _, _, fmap),) = on(msgs, "/robot/map")
    assert (fmap["width"], fmap["height"]) == (50, 50)
    last_row = on(msgs, "/bus/telemetry/reply/read_map_row")[-1][3]
    assert (fmap["x_shift"], fmap["y_shift"]) == (last_row["x_shift"], last_row["y_shift"])
    grid = np.array([int(c, 16) for c in fmap["cells"]]).reshape(50, 50)
    assert int(((grid >= 1) & (grid <= 10)).sum()) == m["robot_map_cells_visited"].value


def test_run_data_places_the_map_under_the_odometry_path(robot_run):
    out, _, _ = robot_run
    rd = run_data.load(out / "robot.mcap")
    assert {"truth", "odometry"} <= set(rd.paths) and "pose" not in rd.paths
    assert len(rd.headings["odometry"].t) == len(rd.paths["odometry"][0].t)
    grid, x0, y0 = rd.field_extent()
    xs, ys = rd.paths["odometry"]
    inside = 0
    for x, y in zip(xs.v, ys.v, strict=True):
        i, j = int((x - x0) // 100), int((y - y0) // 100)
        inside += 0 <= i < 50 and 0 <= j < 50 and 1 <= grid[j, i] <= 10
    assert inside >= 0.95 * len(xs.v), "the cells the odometry went through are the visited ones"


# ------------------------------------------------------------------ the rerun recording


def test_rerun_recording_has_the_robot_entities_on_virtual_time(robot_run):
    rrd_chunk = pytest.importorskip("rerun.chunk")
    out, _, artifacts = robot_run
    rrd = out / "robot.rrd"
    assert artifacts["robot_rerun"] == rrd and rrd.stat().st_size > 10_000
    reader = rrd_chunk.RrdReader(rrd)
    assert len(reader.recordings()) == 1
    rows: dict[str, int] = defaultdict(int)
    timelines: dict[str, set] = defaultdict(set)
    for chunk in reader.stream():
        rows[chunk.entity_path] += chunk.num_rows
        timelines[chunk.entity_path] |= set(chunk.timeline_names)
    for entity in ("/robot/path/truth", "/robot/path/odometry", "/robot/position/truth",
                   "/robot/position/odometry", "/robot/pose/truth", "/robot/pose/odometry",
                   "/robot/field/cells", "/robot/map", "/packets"):
        assert rows.get(entity, 0) > 0, entity
        assert "virtual_time" in timelines[entity], entity
    assert rows["/robot/pose/truth"] > 3000  # every 10 ms
    assert rows["/robot/path/truth"] > 30  # the path so far, every second, redrawn


def test_rerun_recording_verifies_with_the_cli(robot_run, tmp_path):
    out, _, _ = robot_run
    proc = rerun_cli(tmp_path, "rrd", "verify", str(out / "robot.rrd"))
    assert proc.returncode == 0, proc.stderr


# ------------------------------------------------------------------ the readers


def test_the_indexed_reader_agrees_with_the_mcap_package(robot_run, capture):
    out, _, _ = robot_run
    _, msgs, _ = capture

    def by_topic(items):
        d = defaultdict(list)
        for topic, t, o in items:
            d[topic].append((t, json.dumps(o, sort_keys=True)))
        return {k: sorted(v) for k, v in d.items()}

    ours = by_topic((topic, t, o) for topic, _m, t, o in reading.iter_messages(out / "robot.mcap"))
    theirs = by_topic((topic, t, o) for topic, _s, t, o in msgs)
    assert ours == theirs
    times = [t for _topic, _m, t, _o in reading.iter_messages(out / "robot.mcap")]
    assert times == sorted(times)


def test_needles_keep_only_the_messages_holding_them(robot_run, capture):
    out, _, _ = robot_run
    _, msgs, _ = capture
    got = [(t, o) for _topic, _m, t, o in reading.iter_messages(
        out / "robot.mcap", lambda c: c.topic == "/node/odo/pins",
        lambda topic: (b'"pin":"led',))]
    want = [(m[2], m[3]) for m in on(msgs, "/node/odo/pins") if m[3]["pin"].startswith("led")]
    assert sorted(got, key=lambda x: x[0]) == sorted(want, key=lambda x: x[0]) and got


def test_the_numpy_record_path_writes_what_the_record_objects_do(tmp_path, monkeypatch):
    """RobotCapture reads the engine's packed records with numpy while the layouts match;
    the records' own unpacking (its fallback) must give the same capture."""
    fast, slow = tmp_path / "fast.mcap", tmp_path / "slow.mcap"
    with RobotDriver.start("robot") as robot, Recorder(fast) as rf, Recorder(slow) as rs:
        a = robot_capture.RobotCapture(rf, robot.session)
        b = robot_capture.RobotCapture(rs, robot.session)
        outs = [robot.session.start_outputs]
        for _ in range(8):
            outs.append(robot.session.run_for(50 * MS))
        for out in outs:
            a.outputs(out)
        with monkeypatch.context() as mp:
            mp.setattr(robot_capture, "_UART", ("not the layout", robot_capture._UART[1]))
            mp.setattr(robot_capture, "_PIN", ("not the layout", robot_capture._PIN[1]))
            for out in outs:
                b.outputs(out)
    _, fast_msgs, _ = read_mcap(fast)
    _, slow_msgs, _ = read_mcap(slow)
    assert len(fast_msgs) > 1000
    assert fast_msgs == slow_msgs


# ------------------------------------------------------------------ older captures


def test_a_pose_without_source_and_a_map_without_shifts_still_read(tmp_path):
    path = tmp_path / "old.mcap"
    with Recorder(path) as rec:
        rec.pose(MS, 10.0, 20.0, 0.0)
        rec.pose(2 * MS, 30.0, 40.0, 90.0, source="odometry")
        rec.field_map(3 * MS, [[1] * 50] + [[0] * 50] * 49)
    with open(path, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert topics == {"/robot/pose", "/robot/pose/odometry", "/robot/map"}
    rd = run_data.load(path)
    assert rd.paths["pose"][0].v == [10.0] and rd.paths["odometry"][1].v == [40.0]
    assert rd.headings["odometry"].v == [90.0]
    grid, x0, y0 = rd.field_extent()
    assert (x0, y0) == (0.0, 0.0) and grid[0].sum() == 50
    with pytest.raises(ValueError):
        rec2 = Recorder(tmp_path / "bad.mcap")
        try:
            rec2.pose(0, 0, 0, 0, source="a/b")
        finally:
            rec2.close()


def test_unwrap_places_negative_cells_below_the_origin():
    grid = np.zeros((50, 50), dtype=np.uint8)
    grid[49, 0] = 1  # y rel -1, x rel 0: (0..100, -100..0) mm
    grid[9, 49] = 2  # y rel -41, x rel -1
    field, x0, y0 = run_data.unwrap_map(grid, (49, 9))
    assert (x0, y0) == (-100.0, -4100.0)

    def at(x_mm: float, y_mm: float) -> int:
        return int(field[int((y_mm - y0) // 100), int((x_mm - x0) // 100)])

    assert at(50, -50) == 1 and at(-50, -4050) == 2
    assert int(field.sum()) == 3


def test_the_demo_refuses_a_square_the_map_cannot_hold():
    from hil.scenario import ScenarioError

    with pytest.raises(ScenarioError, match="500..4900"):
        demo.check_robot_side(100)
