"""A reference kinematic simulation of UMBmark square runs (numpy; no firmware involved).

An ideal differential drive whose wheels really cover ``actual.ksp_right`` / ``actual.ksp_left``
mm per encoder count and are ``actual.wheelbase_mm`` apart, with an odometry that integrates the
same counts with the ``odometry`` constants. An idealised controller sees only the counts and the
odometry:

* a straight leg holds the odometry heading (the wheel with the smaller odometry constant steps
  ``counts_per_step`` counts per step, the other the rounded count that keeps the odometry
  distances of the two wheels equal) until the odometry has gone ``side_mm`` along the leg;
* a turn in place steps the wheels in opposite directions (the same equal-distance rule) until
  the odometry heading is the next multiple of 90°, so turn residuals do not add up.

Each step is one constant-curvature segment, integrated with the midpoint rule, for the real pose
and for the odometry alike. The optional noise is wheel slip: each wheel's real travel in a step
is multiplied by (1 + ξ), ξ normal with standard deviation ``slip_per_count / sqrt(counts)``,
so the variance per distance does not depend on the step size. The odometry never sees it.

This is the reference the UMBmark tests check :mod:`hil.robot.umbmark` against; the frame and
the run directions are those of that module.
"""

from __future__ import annotations

import math

import numpy as np

from hil.robot.umbmark import DIRECTIONS, Geometry, Point, RunResult

HALF_PI = 0.5 * math.pi


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class _Robot:
    """Real and odometry poses of one run, advanced by per-step wheel counts."""

    def __init__(
        self,
        actual: Geometry,
        odometry: Geometry,
        counts_per_step: int,
        slip_per_count: float,
        rng: np.random.Generator | None,
        path_every: int,
    ) -> None:
        self.actual = actual
        self.odometry = odometry
        self.step = int(counts_per_step)
        self.slip = float(slip_per_count)
        if self.slip > 0.0 and rng is None:
            raise ValueError("slip_per_count > 0 needs rng (a seeded numpy Generator)")
        self.rng = rng
        self.every = max(1, int(path_every))
        self.true = (0.0, 0.0, 0.0)
        self.odo = (0.0, 0.0, 0.0)
        self.record = True
        self.path_true: list[np.ndarray] = [np.zeros((1, 2))]
        self.path_odo: list[np.ndarray] = [np.zeros((1, 2))]

    @staticmethod
    def _integrate(pose, d_r: np.ndarray, d_l: np.ndarray, wheelbase: float):
        x0, y0, th0 = pose
        ds = 0.5 * (d_r + d_l)
        dth = (d_r - d_l) / wheelbase
        th = th0 + np.cumsum(dth)
        mid = th - 0.5 * dth
        x = x0 + np.cumsum(ds * np.cos(mid))
        y = y0 + np.cumsum(ds * np.sin(mid))
        return x, y, th

    def _plan(self, n_steps: int, sign_r: int, sign_l: int):
        """Count increments per step for ``n_steps`` steps keeping the odometry distances of
        the two wheels equal in magnitude; signs give the direction of each wheel."""
        kr, kl = self.odometry.ksp_right, self.odometry.ksp_left
        lead = np.arange(1, n_steps + 1, dtype=np.int64) * self.step
        if kr <= kl:  # the right wheel needs more counts per mm: it leads
            n_r = lead
            n_l = np.rint(lead * (kr / kl)).astype(np.int64)
        else:
            n_l = lead
            n_r = np.rint(lead * (kl / kr)).astype(np.int64)
        dn_r = np.diff(n_r, prepend=0) * sign_r
        dn_l = np.diff(n_l, prepend=0) * sign_l
        return dn_r, dn_l

    def _odometry_of(self, dn_r: np.ndarray, dn_l: np.ndarray):
        o = self.odometry
        return self._integrate(self.odo, dn_r * o.ksp_right, dn_l * o.ksp_left, o.wheelbase_mm)

    def _apply(self, dn_r: np.ndarray, dn_l: np.ndarray, odo_xyz) -> None:
        a = self.actual
        d_r = dn_r * a.ksp_right
        d_l = dn_l * a.ksp_left
        if self.slip > 0.0 and self.rng is not None:  # __init__ refuses slip without rng
            for d, dn in ((d_r, dn_r), (d_l, dn_l)):
                scale = self.slip / np.sqrt(np.maximum(np.abs(dn), 1))
                d *= 1.0 + scale * self.rng.standard_normal(d.shape[0])
        x, y, th = self._integrate(self.true, d_r, d_l, a.wheelbase_mm)
        self.true = (float(x[-1]), float(y[-1]), float(th[-1]))
        ox, oy, oth = odo_xyz
        self.odo = (float(ox[-1]), float(oy[-1]), float(oth[-1]))
        if self.record:
            e = self.every
            self.path_true.append(np.column_stack((x[e - 1 :: e], y[e - 1 :: e])))
            self.path_odo.append(np.column_stack((ox[e - 1 :: e], oy[e - 1 :: e])))
            self.path_true.append(np.array([[x[-1], y[-1]]]))
            self.path_odo.append(np.array([[ox[-1], oy[-1]]]))

    def straight(self, distance: float, heading: float) -> None:
        """Drive until the odometry has covered ``distance`` along ``heading``."""
        kmin = min(self.odometry.ksp_right, self.odometry.ksp_left)
        n = int(distance / (kmin * self.step) * 1.01) + 4
        dn_r, dn_l = self._plan(n, +1, +1)
        ox, oy, oth = self._odometry_of(dn_r, dn_l)
        along = (ox - self.odo[0]) * math.cos(heading) + (oy - self.odo[1]) * math.sin(heading)
        k = int(np.argmin(np.abs(along - distance))) + 1
        self._apply(dn_r[:k], dn_l[:k], (ox[:k], oy[:k], oth[:k]))

    def turn_to(self, heading: float) -> None:
        """Turn in place until the odometry heading is closest to ``heading``."""
        remaining = _wrap(heading - self.odo[2])
        sign = 1 if remaining >= 0.0 else -1
        o = self.odometry
        kmin = min(o.ksp_right, o.ksp_left)
        n = int(abs(remaining) * o.wheelbase_mm / (2.0 * kmin * self.step) * 1.01) + 4
        dn_r, dn_l = self._plan(n, +sign, -sign)
        ox, oy, oth = self._odometry_of(dn_r, dn_l)
        k = int(np.argmin(np.abs((oth - self.odo[2]) - remaining))) + 1
        self._apply(dn_r[:k], dn_l[:k], (ox[:k], oy[:k], oth[:k]))

    def paths(self) -> tuple[list[Point], list[Point]]:
        def points(segments: list[np.ndarray]) -> list[Point]:
            return [(float(px), float(py)) for px, py in np.concatenate(segments)]

        return points(self.path_true), points(self.path_odo)


def drive_square(
    actual: Geometry,
    odometry: Geometry,
    direction: str,
    side_mm: float = 4000.0,
    *,
    index: int = 0,
    counts_per_step: int = 1,
    slip_per_count: float = 0.0,
    rng: np.random.Generator | None = None,
    path_points: int | None = 400,
) -> RunResult:
    """One square run in ``direction`` ("cw" or "ccw"); returns its end error (true − odo).

    ``path_points`` decimates the recorded paths to about that many points (None: no paths).
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be 'cw' or 'ccw', got {direction!r}")
    if side_mm <= 0.0:
        raise ValueError(f"side_mm must be > 0, got {side_mm!r}")
    if counts_per_step < 1:
        raise ValueError(f"counts_per_step must be >= 1, got {counts_per_step!r}")
    if slip_per_count < 0.0 or (slip_per_count > 0.0 and rng is None):
        raise ValueError("slip_per_count must be >= 0, and > 0 needs a numpy Generator (rng)")
    turn = HALF_PI if direction == "ccw" else -HALF_PI
    # about path_points points over the four legs (the turns add a few more)
    every = 1
    if path_points is not None:
        counts = 4.0 * side_mm / min(odometry.ksp_right, odometry.ksp_left)
        every = max(1, int(counts / counts_per_step / max(path_points, 4)))
    robot = _Robot(actual, odometry, counts_per_step, slip_per_count, rng, every)
    robot.record = path_points is not None
    for leg in range(4):
        heading = leg * turn
        robot.straight(side_mm, heading)
        robot.turn_to(_wrap(heading + turn))  # the last one brings it back to heading 0
    path_true = path_odo = None
    if path_points is not None:
        path_true, path_odo = robot.paths()
    return RunResult(
        direction=direction,
        index=index,
        err_x_mm=robot.true[0] - robot.odo[0],
        err_y_mm=robot.true[1] - robot.odo[1],
        path_true=path_true,
        path_odo=path_odo,
    )


def drive_umbmark(
    actual: Geometry,
    odometry: Geometry,
    side_mm: float = 4000.0,
    runs_per_direction: int = 5,
    *,
    counts_per_step: int = 1,
    slip_per_count: float = 0.0,
    rng: np.random.Generator | None = None,
    path_points: int | None = 400,
) -> list[RunResult]:
    """``runs_per_direction`` cw runs then as many ccw runs. Without noise the runs of one
    direction are identical, so each direction is simulated once and repeated."""
    runs: list[RunResult] = []
    for direction in DIRECTIONS:
        first = None
        for i in range(runs_per_direction):
            if first is not None and slip_per_count == 0.0:
                runs.append(
                    RunResult(direction, i, first.err_x_mm, first.err_y_mm, None, None)
                )
                continue
            run = drive_square(
                actual, odometry, direction, side_mm, index=i,
                counts_per_step=counts_per_step, slip_per_count=slip_per_count, rng=rng,
                path_points=path_points if i == 0 else None,
            )
            first = first or run
            runs.append(run)
    return runs
