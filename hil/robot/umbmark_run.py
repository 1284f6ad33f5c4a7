"""UMBmark on the whole simulated robot (docs/umbmark.md): the square run clockwise and
counter-clockwise by dsODO's own sequencer, the errors measured against the kinematics'
ground truth, the correction computed and loaded into dsODO over telemetry, the runs repeated.

Each run is its own engine process (a fresh robot at the origin, as UMBmark starts every run
from the same spot), seeded from the campaign's seed and the run's place in it, so the result
does not depend on how many run at once; `workers` engines run side by side.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

from hil.engine import link
from hil.engine.bench import TIMINGS, Bench, BenchError, RobotParams
from hil.plant import PlantParams
from hil.robot.driver import MS, OP_EQ, SEQ_DONE, RobotDriver, RobotError, Step
from hil.robot.umbmark import Geometry, RunResult, UmbmarkResult, analyse
from protocol import supervisor

DIRECTIONS = ("cw", "ccw")
SIDE_MM = 4000
RUNS = 5
SPEED_MM_S = 300  # dsODO's cruise limit in mode B (firmware/dsodo/nav.h NAV_V_MAX)


@dataclass(frozen=True)
class Campaign:
    """What to run: the robot (fixtures/robots/NAME.toml, with overrides), the square, the
    number of runs per direction, the seed and the parallelism."""

    robot: str = "rino_umbmark"
    side_mm: int = SIDE_MM
    runs: int = RUNS
    seed: int = 1
    workers: int = 0  # 0: one per CPU
    bench: str = "robot"
    overrides: tuple[tuple[str, float], ...] = ()  # RobotSpec fields, e.g. wheelbase_mm
    timing: str = ""  # every node's time model ("timed", "zero"); "" keeps the bench's

    def check(self) -> None:
        """Refuse what cannot run (ValueError / BenchError with the reason)."""
        if not 500 <= self.side_mm <= 4900:
            raise ValueError(f"side {self.side_mm} mm: UMBmark squares here are 500..4900 mm "
                             "(the supervisor's field map is 5 m wide)")
        if not 1 <= self.runs <= 50:
            raise ValueError(f"runs {self.runs}: 1..50 per direction")
        if self.workers < 0:
            raise ValueError(f"workers {self.workers}: 0 (one per CPU) or more")
        if self.timing not in ("", *TIMINGS):
            raise ValueError(f"timing {self.timing!r}: one of {', '.join(TIMINGS)}")
        self.bench_for(0).check()

    def nominal(self) -> Geometry:
        """What the firmware believes (the robot file's [nominal])."""
        p = RobotParams.load(self.robot)
        bench = Bench.load(self.bench)
        plant = PlantParams.load(bench.plants[0].params)
        counts_per_rev = plant.encoder_cpr * plant.decoding * plant.gear_ratio
        return Geometry.from_wheels(p.nominal_wheelbase_mm, p.nominal_wheel_diameter_mm,
                                    p.nominal_wheel_diameter_mm, counts_per_rev)

    def bench_for(self, run_seed: int) -> Bench:
        """The whole-robot bench with this campaign's robot, seeded for one run."""
        b = Bench.load(self.bench)
        if b.robot is None:
            raise BenchError(f"bench {self.bench!r} has no [robot]")
        overrides: dict[str, Any] = dict(self.overrides)  # float fields, checked by RobotSpec
        robot = replace(b.robot, params=self.robot, seed=run_seed, **overrides)
        return replace(b, robot=robot).with_timing(self.timing)


def square(direction: str, side_mm: int) -> list[Step]:
    """The UMBmark square as sequencer steps: go to each corner by odometry (mode B), turning
    in place toward the next one; cw turns right at every corner, ccw left."""
    s = side_mm if direction == "ccw" else -side_mm
    corners = [(side_mm, 0), (side_mm, s), (0, s), (0, 0)]
    steps: list[Step] = []
    for i, (x, y) in enumerate(corners):
        if i:
            steps.append(Step("T", x, y))
        steps.append(Step("P", x, y))
    return steps


def square_timeout_ms(side_mm: int) -> float:
    """How long a square may take: twice its four legs at cruise speed, plus the turns."""
    return 2 * (4 * side_mm / SPEED_MM_S * 1000) + 40_000


def drive_square(robot: RobotDriver, direction: str, side_mm: int, *, chunk_ms: float = 0,
                 on_chunk: Callable[[int], None] | None = None) -> tuple[bool, int, int]:
    """Drive one square on a robot that is up: continuous telemetry on (`c` 1: the odometry's
    path), the square into dsODO's sequencer, run until its END or the timeout (in chunks of
    chunk_ms, reporting each chunk's virtual ms to on_chunk, when given), then 200 ms to
    settle. (done, start ns, end ns)."""
    robot.send("set_telemetry", mode=1)
    robot.load_sequence(square(direction, side_mm))
    robot.send("start_sequence")
    t0 = robot.now_ns
    timeout_ns = square_timeout_ms(side_mm) * MS
    cond = link.cond_var(robot.odo.index, "seq_state", OP_EQ, SEQ_DONE)
    done = False
    while not done and robot.now_ns - t0 < timeout_ns:
        left_ms = (timeout_ns - (robot.now_ns - t0)) / MS
        before = robot.now_ns
        done = robot.run_ms(min(chunk_ms, left_ms) if chunk_ms else left_ms, [cond])
        if on_chunk is not None:
            on_chunk((robot.now_ns - before) // MS)
    t1 = robot.now_ns
    robot.run_ms(200)  # settle: the last `A`, the robot stopped
    return done, t0, t1


def run_seed(seed: int, phase: int, direction: str, index: int) -> int:
    """The noise seed of one run: distinct per campaign seed, phase, direction and index."""
    return (seed * 1000 + phase * 100 + DIRECTIONS.index(direction) * 50 + index) & 0xFFFFFFFF


def run_square(campaign: Campaign, direction: str, index: int, phase: int,
               geometry: Geometry | None) -> RunResult:
    """One run on a fresh robot: ready, geometry loaded (if any), the square, the end error."""
    bench = campaign.bench_for(run_seed(campaign.seed, phase, direction, index))
    with RobotDriver.start(bench) as robot:
        robot.wait_ready()
        if geometry is not None:
            robot.send("set_geometry", **geometry.supervisor_constants())
        done, _, _ = drive_square(robot, direction, campaign.side_mm)
        if not done:
            raise RobotError(f"{direction} run {index}: the square did not end within "
                             f"{square_timeout_ms(campaign.side_mm):.0f} ms")
        x_odo, y_odo, _ = robot.pose()
        x_true, y_true, _ = robot.truth()
        path_odo = [(float(p.x), float(p.y))
                    for p in map(supervisor.ReadMeanReply.of, robot.mean_stream())]
        path_true = [(p.x_mm, p.y_mm) for p in robot.poses[::10]]
    return RunResult(direction, index, x_true - x_odo, y_true - y_odo, path_true, path_odo)


def run_phase(campaign: Campaign, phase: int, geometry: Geometry | None,
              progress: Callable[[RunResult], None] | None = None) -> list[RunResult]:
    """Every run of one phase (0 before, 1 after the correction), in a stable order."""
    jobs = [(d, i) for d in DIRECTIONS for i in range(campaign.runs)]
    workers = campaign.workers or os.cpu_count() or 1
    with ThreadPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        futures = [pool.submit(run_square, campaign, d, i, phase, geometry) for d, i in jobs]
        results = []
        for f in futures:
            r = f.result()
            if progress:
                progress(r)
            results.append(r)
    return results


@dataclass(frozen=True)
class Outcome:
    """A whole UMBmark: both phases' runs and analyses, and the geometry loaded in between."""

    campaign: Campaign
    runs_before: list[RunResult]
    before: UmbmarkResult
    runs_after: list[RunResult]
    after: UmbmarkResult

    @property
    def reduction(self) -> float:
        """E_max,syst before / after."""
        return self.before.e_max_syst / self.after.e_max_syst if self.after.e_max_syst else \
            float("inf")


def umbmark(campaign: Campaign, progress: Callable[[RunResult], None] | None = None) -> Outcome:
    """Measure, correct, measure again."""
    campaign.check()
    nominal = campaign.nominal()
    runs_before = run_phase(campaign, 0, None, progress)
    before = analyse(runs_before, campaign.side_mm, nominal)
    runs_after = run_phase(campaign, 1, before.corrected, progress)
    after = analyse(runs_after, campaign.side_mm, before.corrected)
    return Outcome(campaign, runs_before, before, runs_after, after)
