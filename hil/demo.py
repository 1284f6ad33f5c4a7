"""`hil demo` and `hil run`: a closed-loop run on the simulator with a report, a plot, a capture.

The demo brings up two motor controllers on one bus (ID assignment under chip select), runs
the seed's Photo 2 step (fixtures/scenarios/photo2_step.toml) on the bench plant, and writes
into --out (default out/demo/): report.txt (and report.json with --json), photo2_step.png
(speed setpoint, measured speed and PWM against time), run.mcap and run.rrd; then a
fault-injection campaign (fuzz.json), then the whole robot (`run_robot`): one UMBmark square
driven by dsODO and two dsPID controllers on the engine, with robot_path.png, robot.mcap and
robot.rrd. `hil run SCENARIO` does the first part for any scenario file.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hil.capture import run_data
from hil.capture.recorder import Recorder
from hil.capture.robot_capture import RobotCapture
from hil.emulators.heartbeat import Heartbeat
from hil.engine.bench import Bench, RobotParams
from hil.fuzz import campaign
from hil.progress import progress_bar
from hil.report import Limit, Limits, Measurement, Record, render_table
from hil.robot.driver import RobotDriver, RobotError
from hil.robot.umbmark import square_error
from hil.robot.umbmark_run import SPEED_MM_S, Campaign, drive_square, run_seed, square_timeout_ms
from hil.scenario import Scenario, ScenarioError, run_scenario
from hil.targets import make_target
from hil.targets.base import NS_PER_MS, PLANT
from hil.targets.capture_observer import CaptureObserver
from hil.targets.observer import RigObserver
from hil.targets.rig import Rig
from protocol import supervisor

DEFAULT_OUT = Path("out/demo")


def _capture(out: Path, target_desc: str, scenario: str) -> CaptureObserver:
    return CaptureObserver(out / "run.mcap", metadata={"target": target_desc, "scenario": scenario})


def _rerun_view(mcap: Path) -> Path:
    """Turn the capture into a rerun recording next to it (virtual-time timeline)."""
    from hil.capture.rerun_view import write_rrd  # rerun takes 0.4 s to import: only here

    rrd = mcap.with_suffix(".rrd")
    write_rrd(run_data.load(mcap), rrd)
    return rrd


def plot_run(rig: Rig, path: Path, title: str) -> Path:
    """PNG of the run: setpoint, measured speed (A polls), true speed, and PWM duty."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = rig.trace
    if tr is None:
        raise ValueError("plot_run needs the trace of a rig made with trace=True")
    n = len(rig.mcs)
    fig, axes = plt.subplots(n, 1, figsize=(10, 3.2 * n), sharex=True, squeeze=False)
    for i, mc in enumerate(rig.mcs):
        ax = axes[i][0]
        ax.plot(tr.t_ms, tr.setpoint[i], color="0.4", ls="--", lw=1, label="setpoint (W)")
        ax.plot(tr.t_ms, tr.speed[i], color="tab:green", lw=0.8, alpha=0.7, label="plant speed")
        polls = mc.polls
        ax.plot([p.t_ns / NS_PER_MS for p in polls], [p.speed for p in polls], ".",
                color="tab:blue", ms=3, label="measured (A poll)")
        ax.set_ylabel(f"{mc.name} speed, mm/s")
        ax.grid(alpha=0.3)
        pwm = ax.twinx()
        pwm.plot(tr.t_ms, [d * 100 for d in tr.duty[i]], color="tab:red", lw=0.7, alpha=0.6)
        pwm.set_ylabel("PWM duty, %", color="tab:red")
        pwm.set_ylim(0, 100)
        if i == 0:
            ax.legend(loc="upper left", fontsize=8)
    axes[-1][0].set_xlabel("virtual time, ms")
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _progress(total_ms: int, enabled: bool):
    if not enabled:
        return None, None
    # enabled=None: a bar on a terminal, nothing when stderr is a file or a pipe (CI logs).
    bar = progress_bar(total_ms, unit="ms", desc="virtual time", enabled=None)
    return bar, bar.update


def run(
    scenario_name: str,
    *,
    target_spec: str = "sim",
    out: Path = DEFAULT_OUT,
    plot: bool = True,
    capture: bool = True,
    progress: bool = True,
    id_check: bool = True,
    fuzz_cases: int = 0,
    bench: str | None = None,
    robot_side_mm: int = 0,
) -> Record:
    """Run one scenario on a fresh rig (on `bench`, a bench file, when given); write the
    outputs into `out`; then the fuzz campaign (fuzz_cases > 0) and the whole-robot square
    (robot_side_mm > 0, `run_robot`); return the record."""
    scenario = Scenario.load(scenario_name)
    if bench is not None and target_spec != "sim":
        raise ScenarioError(f"--bench {bench}: a bench file runs on the sim target only")
    if bench is not None:
        Bench.load(bench)  # a bad bench file is refused before anything is written
    if robot_side_mm:
        check_robot_side(robot_side_mm)
    out.mkdir(parents=True, exist_ok=True)
    opts = ({"bench": bench} if bench else {"mcs": scenario.mcs}) if target_spec == "sim" else {}
    target = make_target(target_spec, **opts)
    observers: list[RigObserver] = []
    cap = _capture(out, target.description, scenario.name) if capture else None
    if cap is not None:
        observers.append(cap)
    rig = Rig(
        target,
        plant=scenario.plant if target.has(PLANT) else None,
        heartbeat=Heartbeat(jitter_ns=scenario.heartbeat_jitter_ns),
        observers=observers,
        trace=True,
    )
    bar = None
    try:
        if len(rig.mcs) < scenario.mcs:
            raise ScenarioError(f"{scenario.name} needs {scenario.mcs} controller(s); "
                                f"{target.description} has {len(rig.mcs)}")
        rig.start(assign_ids="12"[: len(rig.mcs)])
        pre: list[Measurement] = []
        if id_check:
            pre.append(_ids_answer(rig))
        bar, update = _progress(scenario.duration_ms, progress)
        record = run_scenario(scenario, rig, limits=Limits.load(), progress=update)
    finally:
        if bar is not None:
            bar.close()
        rig.close()
        if cap is not None:
            cap.close()
    artifacts = {}
    if plot and rig.trace is not None and rig.trace.t_ms:
        title = scenario.doc or scenario.name
        artifacts["plot"] = plot_run(rig, out / f"{scenario.name}.png", title)
    if cap is not None:
        artifacts["capture"] = cap.path
        artifacts["rerun"] = _rerun_view(cap.path)
    post: list[Measurement] = []
    if fuzz_cases:
        post.append(_fuzz(out, fuzz_cases, progress))
        artifacts["fuzz"] = out / "fuzz.json"
    if robot_side_mm:
        robot_measurements, robot_artifacts = run_robot(
            out, side_mm=robot_side_mm, plot=plot, capture=capture, progress=progress
        )
        post.extend(robot_measurements)
        artifacts.update(robot_artifacts)
    measurements = tuple(pre) + record.measurements + tuple(post)
    return Record(record.name, measurements, record.meta, artifacts)


def _fuzz(out: Path, cases: int, progress: bool) -> Measurement:
    """A short fault-injection campaign on one simulated controller: every case must pass."""
    result = campaign.run(
        campaign.Config(
            cases=cases, seed=1, reproducers=out / "reproducers", progress=progress
        )
    )
    summary = result.to_json()
    (out / "fuzz.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return Measurement(
        "fuzz_failed_cases",
        result.failed,
        f"of {result.cases}",
        0,
        0,
        result.failed == 0 and result.cases == cases,
        {"faults": len(summary["faults"]), "cases_per_s": summary["cases_per_s"]},
    )


def _ids_answer(rig: Rig) -> Measurement:
    """Every controller answers `e` under its new ID (the ID assignment worked)."""
    answered = 0
    for mc in rig.mcs:
        try:
            mc.read_status()
            answered += 1
        except AssertionError:
            pass
    n = len(rig.mcs)
    return Measurement("ids_assigned", answered, "of " + str(n), n, n, answered == n,
                       {"ids": "".join(mc.id for mc in rig.mcs)})


def write_report(record: Record, out: Path, as_json: bool) -> str:
    """Write report.txt (and report.json); return the table text."""
    table = render_table(record)
    (out / "report.txt").write_text(table + "\n", encoding="utf-8")
    if as_json:
        (out / "report.json").write_text(record.to_json() + "\n", encoding="utf-8")
    return table


# ---------------------------------------------------------------------- the whole robot

ROBOT = "rino_umbmark"  # fixtures/robots: systematic odometry errors, small noise
ROBOT_BENCH = "robot"  # fixtures/benches: dsODO + two dsPID + plants + kinematics
ROBOT_SIDE_MM = 4000
ROBOT_DIRECTION = "cw"
ROBOT_CHUNK_MS = 1000  # the square is run in steps of this much virtual time (progress)


def predicted_error(side_mm: float, direction: str = ROBOT_DIRECTION,
                    robot: str = ROBOT) -> tuple[float, float]:
    """The end error (true - odometry, mm) the robot file's systematic errors predict for one
    square (hil/robot/umbmark.py's model): a pivot really turns (D_R + D_L) / 2D * b / b' of
    what the odometry counts; a "straight" leg really curves by L (D_R - D_L) / (D b')."""
    p = RobotParams.load(robot)
    d, b = p.nominal_wheel_diameter_mm, p.nominal_wheelbase_mm
    d_r, d_l, b_real = p.wheel_diameter_right_mm, p.wheel_diameter_left_mm, p.wheelbase_mm
    scale = (d_r + d_l) / (2 * d)
    alpha = 0.5 * math.pi * (1 - scale * b / b_real)
    beta = side_mm * (d_r - d_l) / (d * b_real)
    return square_error(alpha, beta, side_mm * scale, direction)


def _plan(side_mm: int) -> Campaign:
    return Campaign(robot=ROBOT, side_mm=side_mm, runs=1, bench=ROBOT_BENCH)


def check_robot_side(side_mm: int) -> None:
    """ScenarioError unless the robot part can run a square of this side."""
    try:
        _plan(side_mm).check()
    except ValueError as e:
        raise ScenarioError(f"--robot-side: {e}") from None


def _controllers_up(robot: RobotDriver) -> int:
    """How many motor controllers dsODO brought up (0 when the bring-up failed)."""
    try:
        robot.wait_ready()
    except RobotError:
        pass
    return sum(robot.odo.read_var(f"mc{i}_ok") == 1 for i in (1, 2))


def _drive_square(robot: RobotDriver, side_mm: int, progress: bool) -> tuple[bool, int, int]:
    """The square by dsODO's sequencer (hil umbmark's), with a progress bar; (done, t0, t1)."""
    bar, update = _progress(int(square_timeout_ms(side_mm)), progress)
    try:
        return drive_square(robot, ROBOT_DIRECTION, side_mm, chunk_ms=ROBOT_CHUNK_MS,
                            on_chunk=update)
    finally:
        if bar is not None:
            bar.close()


def run_robot(
    out: Path,
    *,
    side_mm: int = ROBOT_SIDE_MM,
    plot: bool = True,
    capture: bool = True,
    progress: bool = True,
) -> tuple[list[Measurement], dict[str, Path]]:
    """The demo's whole-robot part: one UMBmark square (clockwise, `side_mm`, at dsODO's
    300 mm/s) by the robot `rino_umbmark` on the bench `robot`, before any correction.

    Writes robot_path.png (plot), robot.mcap and robot.rrd (capture) into `out`; returns the
    measurements (bring-up, square done, end error against the model, distance, times, map
    cells visited) and the files written.
    """
    wall0 = time.monotonic()
    plan = _plan(side_mm)
    plan.check()  # ValueError for a side the field map cannot hold
    seed = run_seed(plan.seed, 0, ROBOT_DIRECTION, 0)
    out.mkdir(parents=True, exist_ok=True)
    rec = None
    if capture:
        rec = Recorder(out / "robot.mcap", metadata={
            "target": "sim (the whole robot on the engine)", "bench": ROBOT_BENCH,
            "robot": ROBOT, "scenario": f"umbmark square {ROBOT_DIRECTION} {side_mm} mm",
            "seed": seed})
    try:
        run = _square_run(plan.bench_for(seed), side_mm, rec, progress)
    except BaseException:
        if rec is not None:
            rec.close()
        raise
    run.wall_s = time.monotonic() - wall0
    measurements = run.measurements()
    artifacts: dict[str, Path] = {}
    if rec is not None:
        for m in measurements:
            rec.verdict(run.t_end_ns, m.name, "pass" if m.passed else "fail", value=m.value)
        rec.close()
        artifacts["robot_capture"] = rec.path
        artifacts["robot_rerun"] = _rerun_view(rec.path)
    if plot:
        artifacts["robot_plot"] = plot_robot(out / "robot_path.png", run)
    return measurements, artifacts


def _square_run(bench: Bench, side_mm: int, rec: Recorder | None, progress: bool) -> RobotRun:
    """Start the robot, bring it up, drive the square, read where it ended and its map."""
    robot = RobotDriver.start(bench)
    capture = None
    try:
        if rec is not None:
            capture = RobotCapture(rec, robot.session, threaded=True)
            capture.outputs(robot.session.start_outputs)
            robot.on_outputs(capture.outputs)
            robot.on_send(capture.telemetry_request)
        up = _controllers_up(robot)
        done, t0, t1 = _drive_square(robot, side_mm, progress) if up == 2 else (False, 0, 0)
        odo = robot.pose()
        truth = robot.session.pose()
        grid = robot.field_map()
        if capture is not None:
            capture.field_map(robot.now_ns, grid)
        run = RobotRun(
            side_mm=side_mm, up=up, done=done, square_s=(t1 - t0) / 1e9,
            t_end_ns=robot.now_ns, odometry_end=odo,
            true_end=(truth.x_mm, truth.y_mm, truth.theta_deg),
            predicted=predicted_error(side_mm),
            distance_mm=0.5 * (truth.s_left_mm + truth.s_right_mm), grid=grid,
            shift=_map_shift(robot),
            path_true=[(p.x_mm, p.y_mm) for p in robot.poses],
            path_odo=[(float(r.x), float(r.y))
                      for r in map(supervisor.ReadMeanReply.of, robot.mean_stream())])
    finally:
        robot.close()
        if capture is not None:
            capture.finish()
    return run


def _map_shift(robot: RobotDriver) -> tuple[int, int] | None:
    """(x_shift, y_shift) of the last `$` reply: where the field starts in the wrapped map."""
    cls = supervisor.ReadMapRowReply
    rows = [p for p in robot.packets("$") if len(p.data) == cls.LENGTH]
    if not rows:
        return None
    r = cls.from_data(rows[-1].data)
    return int(r.x_shift), int(r.y_shift)


@dataclass
class RobotRun:
    """What one square gave: the facts the measurements and the plot are made of."""

    side_mm: int
    up: int  # motor controllers dsODO brought up
    done: bool  # the sequence reached its END
    square_s: float  # virtual time from the sequence's start to its END
    t_end_ns: int  # virtual time at the end of the robot part
    odometry_end: tuple[float, float, float]  # x, y mm, heading deg (`A`)
    true_end: tuple[float, float, float]  # the kinematics'
    predicted: tuple[float, float]  # the error the robot file's systematic errors predict
    distance_mm: float  # true distance driven (mean of the wheels' travel)
    grid: np.ndarray  # the field map as dsODO holds it, [y][x]
    shift: tuple[int, int] | None  # (x_shift, y_shift) of the last `$`
    path_true: list[tuple[float, float]] = field(default_factory=list)
    path_odo: list[tuple[float, float]] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def err(self) -> tuple[float, float]:
        """End error, true - odometry (mm)."""
        return (self.true_end[0] - self.odometry_end[0], self.true_end[1] - self.odometry_end[1])

    @property
    def visited(self) -> int:
        """Map cells with 1..10 visits."""
        return int(((self.grid >= 1) & (self.grid <= 10)).sum())

    @property
    def obstacles(self) -> int:
        """Map cells marked as obstacles."""
        return int((self.grid == 11).sum())

    def measurements(self) -> list[Measurement]:
        """Bring-up, completion, error against the model, distance, times, cells visited."""
        side = self.side_mm
        perimeter = 4 * side
        ex, ey = self.err
        px, py = self.predicted
        # The model leaves out the navigation's arrival radius (10 mm), the noise and the
        # odometry's rounding: 5 % of the predicted error and 30 mm more are allowed.
        tol = 0.05 * math.hypot(px, py) + 30.0
        p = RobotParams.load(ROBOT)
        why_err = (f"before any correction: {ROBOT}'s systematic errors (wheels "
                   f"{p.wheel_diameter_left_mm:g} / {p.wheel_diameter_right_mm:g} mm, axle "
                   f"{p.wheelbase_mm:g} mm; the odometry assumes {p.nominal_wheel_diameter_mm:g}"
                   f" / {p.nominal_wheelbase_mm:g}) predict ({px:.0f}, {py:.0f}) mm for this "
                   "square (hil/robot/umbmark.py's model), within 5 % + 30 mm")
        cells = perimeter / 100  # one 10 cm cell per 100 mm of the square's sides
        dist_tol = 0.02 * perimeter + 60.0
        square = f"{ROBOT_DIRECTION} {side} mm at {SPEED_MM_S} mm/s, robot {ROBOT}"

        def m(name, unit, low, high, why, value, **details) -> Measurement:
            return Limit(name, unit, low, high).measure(value, why=why, **details)

        ends = {"odometry_end": [round(v, 1) for v in self.odometry_end],
                "true_end": [round(v, 1) for v in self.true_end]}
        return [
            m("robot_controllers_up", "of 2", 2, 2, "dsODO brought both dsPID controllers up "
              "(IDs assigned under chip select, checked with R)", self.up),
            m("robot_square_done", "of 1", 1, 1, "dsODO's sequencer reached the square's END "
              "within the timeout", int(self.done), square=square),
            m("robot_odometry_error_x", "mm", round(px - tol), round(px + tol), why_err, ex,
              predicted_mm=px),
            m("robot_odometry_error_y", "mm", round(py - tol), round(py + tol), why_err, ey,
              predicted_mm=py),
            m("robot_odometry_error", "mm", round(math.hypot(px, py) - tol),
              round(math.hypot(px, py) + tol), why_err + " (|true - odometry| at the end)",
              math.hypot(ex, ey), err_x_mm=ex, err_y_mm=ey, **ends),
            m("robot_distance", "m", (perimeter - dist_tol) / 1000, (perimeter + dist_tol) / 1000,
              "true distance driven (the mean of the wheels' travel): the perimeter the "
              "odometry believes, within 2 % and 60 mm (each P ends within dsODO's 10 mm "
              "arrival radius)", self.distance_mm / 1000),
            m("robot_square_time", "s", None, round(square_timeout_ms(side) / 1000),
              "virtual time from the sequence's start to its END", self.square_s,
              virtual_end_s=self.t_end_ns / 1e9),
            m("robot_wall_time", "s", None, None, "wall time of the robot part (engine start "
              "to the map read back, capture included)", self.wall_s),
            m("robot_map_cells_visited", "cells", math.floor(0.9 * cells),
              math.ceil(1.3 * cells + 4), "cells of dsODO's field map with 1..10 visits: "
              "about one per 100 mm of the square's sides", self.visited,
              obstacle_cells=self.obstacles),
        ]


# Cell values (firmware/dsodo/fieldmap.h) -> colour on the PNG: unknown white, visits green
# (darker with more visits), obstacle red, targets A/B/C yellow, blue, violet.
def _map_colours():
    from matplotlib.colors import ListedColormap

    colours = [(1.0, 1.0, 1.0)]
    colours += [(0.75 - 0.05 * n, 0.92 - 0.035 * n, 0.72 - 0.05 * n) for n in range(1, 11)]
    colours += [(0.85, 0.15, 0.15), (0.95, 0.8, 0.15), (0.2, 0.6, 0.95), (0.75, 0.3, 0.9),
                (0.5, 0.5, 0.5)]
    return ListedColormap(colours)


def plot_robot(path: Path, facts: RobotRun) -> Path:
    """PNG of the square: the field map (50 x 50 cells of 10 cm, values written in the known
    cells), the true path, the odometry's path and the end error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path_true, path_odo = facts.path_true, facts.path_odo
    cells_grid, x0, y0 = run_data.unwrap_map(np.asarray(facts.grid), facts.shift)
    n_y, n_x = cells_grid.shape
    cell = run_data.CELL_MM
    fig = plt.figure(figsize=(9, 9.4))
    ax = fig.add_axes((0.09, 0.06, 0.88, 0.86))
    # One mesh draws the cells and their edges (the 10 cm grid).
    x_edges = x0 + cell * np.arange(n_x + 1)
    y_edges = y0 + cell * np.arange(n_y + 1)
    ax.pcolormesh(x_edges, y_edges, cells_grid, cmap=_map_colours(), vmin=-0.5, vmax=15.5,
                  edgecolors="0.88", linewidth=0.2, zorder=0)
    for j, i in zip(*np.nonzero(cells_grid), strict=True):
        ax.text(x0 + (i + 0.5) * cell, y0 + (j + 0.5) * cell, str(int(cells_grid[j, i])),
                ha="center", va="center", fontsize=3.5, color="0.15", zorder=2)
    if path_true:
        xt, yt = zip(*path_true, strict=True)
        ax.plot(xt, yt, color="tab:blue", lw=1.4, label="true path (kinematics)", zorder=3)
    if path_odo:
        xo, yo = zip(*path_odo, strict=True)
        ax.plot(xo, yo, color="tab:orange", lw=1.0, ls="--", marker=".", ms=2,
                label="odometry (`A` every 100 ms)", zorder=4)
    ax.plot([0], [0], "k^", ms=7, label="start", zorder=5)
    if path_true and path_odo:
        (xe, ye), (xb, yb) = path_true[-1], path_odo[-1]
        ax.annotate("", (xe, ye), (xb, yb), zorder=6,
                    arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 1.5})
        ax.plot([], [], color="tab:red", lw=1.5, label="end error (odometry -> truth)")
        ax.plot([xe], [ye], "o", color="tab:blue", ms=6, zorder=6)
        ax.plot([xb], [yb], "s", color="tab:orange", ms=6, zorder=6)
    ex, ey = facts.err
    ax.set_title(f"UMBmark square {ROBOT_DIRECTION}, {facts.side_mm / 1000:g} m at {SPEED_MM_S} "
                 f"mm/s, robot {ROBOT} (no correction)\nend error true - odometry "
                 f"({ex:+.0f}, {ey:+.0f}) mm, |e| {math.hypot(ex, ey):.0f} mm; "
                 f"{facts.visited} map cells visited", fontsize=10)
    xs = [x0, x0 + n_x * cell] + [p[0] for p in path_true]
    ys = [y0, y0 + n_y * cell] + [p[1] for p in path_true]
    ax.set_xlim(min(xs) - 200, max(xs) + 200)
    ax.set_ylim(min(ys) - 200, max(ys) + 200)
    ax.set_aspect("equal")
    ax.set_xlabel("x, mm (forward at the start)")
    ax.set_ylabel("y, mm (left at the start)")
    from matplotlib.patches import Patch

    cmap = _map_colours()
    handles, _labels = ax.get_legend_handles_labels()
    handles += [Patch(facecolor=cmap(3), edgecolor="0.6", label="map cell visited (n visits)"),
                Patch(facecolor=cmap(11), edgecolor="0.6", label="map cell: obstacle (11)"),
                Patch(facecolor=cmap(0), edgecolor="0.6", label="map cell unknown (0)")]
    ax.legend(handles=handles, loc="center", fontsize=8)  # inside the square: empty
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
