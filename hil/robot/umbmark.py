"""UMBmark: measure and correct the systematic dead-reckoning errors of a differential drive.

The method is the one of J. Borenstein and L. Feng, "UMBmark: A Method for Measuring,
Comparing, and Correcting Dead-reckoning Errors in Mobile Robots" (University of Michigan,
1994/1995). This module is the arithmetic only: it takes the end-of-run errors of square runs
driven in both directions and returns the error figures and a corrected odometry geometry. It
does not drive anything and imports nothing heavy (matplotlib is imported by
:func:`render_report` only).

Frame and conventions (the whole module and ``docs/umbmark.md`` use these):

* x forward at the start, y to the left, θ counter-clockwise positive; start pose (0, 0, 0).
* A run drives a square of side L. ``"cw"``: first leg along +x, then a right turn (−90°) at
  every corner; ``"ccw"``: first leg along +x, then left turns (+90°).
* The robot is steered by its own odometry, so it ends where the odometry says (0, 0); the run's
  error is ε = (x_true − x_odo, y_true − y_odo) at the end (``RunResult.err_x_mm/err_y_mm``).

Error model (derived for this frame; ``docs/umbmark.md`` has the derivation):

* α, type A ("wheelbase") error: every nominal 90° turn is in fact a turn of 90° − α, in both
  directions. α > 0 (under-turning) means the real wheelbase is longer than the odometry's.
* β, type B ("wheel-diameter") error: on every straight leg the heading really changes by β
  (counter-clockwise positive) while the odometry believes it drives straight. β > 0 means the
  right wheel covers more ground per count than the odometry assumes, relative to the left one.

To first order in α and β, summing the four legs gives the centres of gravity of the clusters::

    x_cg,cw  = −2L(α + β)     y_cg,cw  = −2L(α + β)
    x_cg,ccw = +2L(β − α)     y_cg,ccw = +2L(α − β)

hence two independent estimates of each angle (radians)::

    α_x = (x_cg,cw + x_cg,ccw) / (−4L)      α_y = (y_cg,cw − y_cg,ccw) / (−4L)
    β_x = (x_cg,cw − x_cg,ccw) / (−4L)      β_y = (y_cg,cw + y_cg,ccw) / (−4L)

which are the paper's expressions: in this frame they come out with the paper's signs. A pure
wheelbase error gives clusters mirrored about the x axis (same x, opposite y; exactly, by the
left-right symmetry of the robot), a pure diameter error clusters mirrored about the y axis
(to first order).

``method="paper"`` uses α = (α_x + α_y)/2, β = (β_x + β_y)/2. The paper gives both estimates;
the mean is the least-squares solution of the four linear equations above and averages the
scatter of both coordinates, and x and y alone carry second-order errors of opposite sign, which
the mean largely cancels (reference simulation, documented robot: the correction reduces
E_max,syst 3× from the x estimates alone, 2.7× from the y ones, 16× from their mean).

``method="exact"`` (the default) solves the same model without linearising: the real path is
four arcs as long as the odometry believes (L) with heading change β, joined by turns of
±(90° − α) (:func:`square_error`); α and β are fitted to the four centre coordinates by least
squares (Gauss-Newton from the paper's estimate; equal weights, like the mean). Why: β is the
heading change over a whole 4 m leg, and a diameter difference of 0.7 % already makes it 8°;
there the first-order formulas misjudge α by 0.4° and β by 0.3°, and the correction reduces
E_max,syst 16× on the documented robot and only 5× in the worst of 20 random robots (reference
simulation), while the exact fit leaves 1 … 5 mm (more than 100× in all of them). For small
errors both give the same numbers; repeating UMBmark with the corrected constants also
converges with the paper's formulas.

From α and β (either method), the paper's formulas:

* Eb = 90° / (90° − α): real over nominal wheelbase; corrected wheelbase b' = Eb · b_nominal.
* R = (L/2) / sin(β/2): radius of the arc actually driven on a "straight" leg (signed, > 0 when
  it curves to the left; infinite when β = 0).
* Ed = (R + b'/2) / (R − b'/2): the real right/left ratio of the distance per count (the wheel
  diameter ratio D_R/D_L when the odometry assumes equal wheels), computed as
  (L + b' sin(β/2)) / (L − b' sin(β/2)) so that β = 0 needs no special case. b' (the corrected
  wheelbase) is used because the wheels really are b' apart.
* Corrected distance per count, keeping the mean of the two unchanged when they were equal (so
  the odometry's scale and its turn rate per count stay as they were)::

      ksp_right' = ksp_right · 2 / (1/Ed + 1)      ksp_left' = ksp_left · 2 / (Ed + 1)

  The right wheel gets 2/(1/Ed + 1), the factor usually quoted as c_L, because of how Ed is
  defined here: Ed > 1 means the right wheel really goes further per count, so its odometry
  constant must grow (the reference simulation confirms it: the swapped assignment makes the
  error worse than no diameter correction at all).

If the odometry already used different constants for the two wheels, Ed measures the ratio of
the real to the assumed right/left ratio, and the same multiplication is still the correction.
UMBmark cannot see a common scale error of both wheels (the square just gets bigger or smaller);
it shows up in α, so b' is the wheelbase that makes the odometry's turns right with the current
scale.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from hil import tables

DIRECTIONS = ("cw", "ccw")
DEFAULT_SIDE_MM = 4000.0
DEFAULT_RUNS_PER_DIRECTION = 5

INT32_MAX = 2**31 - 1
UM_PER_MM = 1000.0
KSP_SCALE = 1e9  # the supervisor's mm per count, times 1e9

Point = tuple[float, float]


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _positive(name: str, value: float) -> float:
    v = _finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


@dataclass(frozen=True)
class RunResult:
    """One square run: its direction, its index and the end error ε = true − odometry (mm).

    ``path_true`` / ``path_odo`` are optional (x, y) polylines in mm of the real path and of the
    path the odometry believed, used only by :func:`render_report`.
    """

    direction: str
    index: int
    err_x_mm: float
    err_y_mm: float
    path_true: list[Point] | None = None
    path_odo: list[Point] | None = None

    def __post_init__(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ValueError(
                f"run direction must be 'cw' or 'ccw', got {self.direction!r}"
            )
        _finite(f"err_x_mm of {self.direction} run {self.index}", self.err_x_mm)
        _finite(f"err_y_mm of {self.direction} run {self.index}", self.err_y_mm)


@dataclass(frozen=True)
class Geometry:
    """The odometry constants: wheelbase (mm) and distance per encoder count (mm) per wheel."""

    wheelbase_mm: float
    ksp_right: float
    ksp_left: float

    def __post_init__(self) -> None:
        _positive("wheelbase_mm", self.wheelbase_mm)
        _positive("ksp_right", self.ksp_right)
        _positive("ksp_left", self.ksp_left)

    @classmethod
    def from_wheels(
        cls,
        wheelbase_mm: float,
        d_right_mm: float,
        d_left_mm: float,
        counts_per_rev: float,
    ) -> Geometry:
        """Geometry from wheel diameters (mm) and encoder counts per wheel revolution.

        ``counts_per_rev`` is per wheel turn, after the gear and the quadrature multiplication
        (e.g. 300 lines × 4 × 30:1 gear = 36000).
        """
        cpr = _positive("counts_per_rev", counts_per_rev)
        return cls(
            wheelbase_mm=wheelbase_mm,
            ksp_right=math.pi * _positive("d_right_mm", d_right_mm) / cpr,
            ksp_left=math.pi * _positive("d_left_mm", d_left_mm) / cpr,
        )

    def wheel_diameters(self, counts_per_rev: float) -> tuple[float, float]:
        """(D_right, D_left) in mm that these constants stand for at ``counts_per_rev``."""
        cpr = _positive("counts_per_rev", counts_per_rev)
        return self.ksp_right * cpr / math.pi, self.ksp_left * cpr / math.pi

    def supervisor_constants(self) -> dict[str, int]:
        """The fields of the supervisor's ``M`` (set_geometry) command.

        ``axle`` in micrometres, ``ksp_r`` / ``ksp_l`` in mm per count × 1e9, each rounded to
        the nearest integer and checked against the int32 range the command accepts (1 … 2³¹−1).
        """
        fields = {
            "axle": round(self.wheelbase_mm * UM_PER_MM),
            "ksp_r": round(self.ksp_right * KSP_SCALE),
            "ksp_l": round(self.ksp_left * KSP_SCALE),
        }
        for name, value in fields.items():
            if not 1 <= value <= INT32_MAX:
                raise ValueError(f"{name} = {value} does not fit the M command (1 … {INT32_MAX})")
        return fields

    @classmethod
    def from_supervisor_constants(cls, axle: int, ksp_r: int, ksp_l: int) -> Geometry:
        """Inverse of :meth:`supervisor_constants` (µm and mm/count × 1e9 back to mm)."""
        return cls(
            wheelbase_mm=_positive("axle", axle) / UM_PER_MM,
            ksp_right=_positive("ksp_r", ksp_r) / KSP_SCALE,
            ksp_left=_positive("ksp_l", ksp_l) / KSP_SCALE,
        )


@dataclass(frozen=True)
class UmbmarkResult:
    """The figures of one UMBmark experiment (mm, degrees) and the geometry it suggests."""

    side_mm: float
    method: str
    n_cw: int
    n_ccw: int
    x_cg_cw: float
    y_cg_cw: float
    x_cg_ccw: float
    y_cg_ccw: float
    r_cg_cw: float
    r_cg_ccw: float
    e_max_syst: float
    alpha_deg: float
    beta_deg: float
    paper_alpha_deg: float
    paper_beta_deg: float
    alpha_x_deg: float
    alpha_y_deg: float
    beta_x_deg: float
    beta_y_deg: float
    fit_rms_mm: float
    radius_mm: float
    ed: float
    eb: float
    nominal: Geometry
    corrected: Geometry

    @property
    def alpha_rad(self) -> float:
        return math.radians(self.alpha_deg)

    @property
    def beta_rad(self) -> float:
        return math.radians(self.beta_deg)


def _centre(runs: Sequence[RunResult]) -> tuple[float, float]:
    n = len(runs)
    return sum(r.err_x_mm for r in runs) / n, sum(r.err_y_mm for r in runs) / n


def square_error(alpha_rad: float, beta_rad: float, side_mm: float, direction: str) -> Point:
    """End error (x, y) in mm that the error model predicts for one run, without linearising.

    The real path is four arcs, each as long as the odometry believes (``side_mm``) with a
    heading change ``beta_rad``, joined by turns in place of ±(90° − α) (+ for "ccw"). The
    odometry believes the robot is back at (0, 0), so the real end point is the error.
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be 'cw' or 'ccw', got {direction!r}")
    sign = 1.0 if direction == "ccw" else -1.0
    step = sign * (0.5 * math.pi - alpha_rad) + beta_rad  # heading change per leg and turn
    half = 0.5 * beta_rad
    chord = side_mm * (math.sin(half) / half if half != 0.0 else 1.0)
    end = sum(cmath.exp(1j * (k * step + half)) for k in range(4)) * chord
    return end.real, end.imag


_FIT_ITERATIONS = 60
_FIT_LIMIT_RAD = 0.7  # 40 degrees: far beyond any plausible calibration error
METHODS = ("exact", "paper")


def _fit_exact(
    alpha0: float, beta0: float, side: float, centres: tuple[float, float, float, float]
) -> tuple[float, float, float]:
    """Least-squares (α, β) of :func:`square_error` to the four centre coordinates, by
    Gauss-Newton from the paper's first-order estimate; returns (α, β, rms residual mm)."""

    def residual(a: float, b: float) -> list[float]:
        xw, yw = square_error(a, b, side, "cw")
        xc, yc = square_error(a, b, side, "ccw")
        return [xw - centres[0], yw - centres[1], xc - centres[2], yc - centres[3]]

    a, b = alpha0, beta0
    h = 1e-6
    for _ in range(_FIT_ITERATIONS):
        r = residual(a, b)
        ja = [(p - m) / (2 * h) for p, m in zip(residual(a + h, b), residual(a - h, b),
                                                strict=True)]
        jb = [(p - m) / (2 * h) for p, m in zip(residual(a, b + h), residual(a, b - h),
                                                strict=True)]
        saa = sum(v * v for v in ja)
        sbb = sum(v * v for v in jb)
        sab = sum(u * v for u, v in zip(ja, jb, strict=True))
        ga = sum(u * v for u, v in zip(ja, r, strict=True))
        gb = sum(u * v for u, v in zip(jb, r, strict=True))
        det = saa * sbb - sab * sab
        if det <= 0.0:
            raise ValueError("UMBmark fit is singular: the errors are outside the model")
        da = -(sbb * ga - sab * gb) / det
        db = -(saa * gb - sab * ga) / det
        a += da
        b += db
        if abs(a) > _FIT_LIMIT_RAD or abs(b) > _FIT_LIMIT_RAD:
            raise ValueError(
                "UMBmark fit diverged: the errors are outside the model "
                "(check the units (mm) and the side length)"
            )
        if abs(da) < 1e-13 and abs(db) < 1e-13:
            break
    rms = math.sqrt(sum(v * v for v in residual(a, b)) / 4.0)
    return a, b, rms


def analyse(
    runs: Iterable[RunResult], side_mm: float, nominal: Geometry, *, method: str = "exact"
) -> UmbmarkResult:
    """UMBmark figures of ``runs`` (both directions, any number of each) on a square of side
    ``side_mm``, driven with the odometry constants ``nominal``.

    ``method="paper"`` takes α and β from the paper's first-order expressions (the mean of the
    x- and y-based estimates). ``method="exact"`` (the default) starts there and solves the
    same error model without the small-angle approximation (:func:`square_error`, least squares
    over the four centre coordinates; for small errors it is the paper's result, its first-order
    least-squares solution being exactly that mean). Eb, R, Ed and the corrected geometry are
    the paper's formulas of whichever α and β were chosen.

    Raises ValueError on a side ≤ 0, an unknown method, a run that is not a RunResult, no run in
    one of the directions, and errors too large for the model (|α| ≥ 90°, an arc radius shorter
    than half the wheelbase, a fit that diverges).
    """
    side = _finite("side_mm", side_mm)
    if side <= 0.0:
        raise ValueError(f"side_mm must be > 0, got {side_mm!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if not isinstance(nominal, Geometry):
        raise ValueError(f"nominal must be a Geometry, got {type(nominal).__name__}")
    runs = list(runs)
    for r in runs:
        if not isinstance(r, RunResult):
            raise ValueError(f"runs must be RunResult objects, got {type(r).__name__}")
    cw = [r for r in runs if r.direction == "cw"]
    ccw = [r for r in runs if r.direction == "ccw"]
    missing = [name for name, group in (("cw", cw), ("ccw", ccw)) if not group]
    if missing:
        raise ValueError(
            f"UMBmark needs runs in both directions: no {' and no '.join(missing)} run "
            f"among the {len(runs)} given"
        )

    x_cw, y_cw = _centre(cw)
    x_ccw, y_ccw = _centre(ccw)
    r_cw = math.hypot(x_cw, y_cw)
    r_ccw = math.hypot(x_ccw, y_ccw)

    k = -4.0 * side
    alpha_x = (x_cw + x_ccw) / k
    alpha_y = (y_cw - y_ccw) / k
    beta_x = (x_cw - x_ccw) / k
    beta_y = (y_cw + y_ccw) / k
    paper_alpha = 0.5 * (alpha_x + alpha_y)
    paper_beta = 0.5 * (beta_x + beta_y)
    if method == "exact":
        alpha, beta, rms = _fit_exact(paper_alpha, paper_beta, side, (x_cw, y_cw, x_ccw, y_ccw))
    else:
        alpha, beta = paper_alpha, paper_beta
        rms = math.sqrt(
            sum(
                (m - p) ** 2
                for m, p in zip(
                    (x_cw, y_cw, x_ccw, y_ccw),
                    (*_linear(alpha, beta, side, "cw"), *_linear(alpha, beta, side, "ccw")),
                    strict=True,
                )
            )
            / 4.0
        )

    alpha_deg = math.degrees(alpha)
    if abs(alpha_deg) >= 90.0:
        raise ValueError(
            f"turn error alpha = {alpha_deg:.1f} deg is outside the model (|alpha| < 90 deg): "
            "check the units (mm) and the side length"
        )
    eb = 90.0 / (90.0 - alpha_deg)
    wheelbase = eb * nominal.wheelbase_mm

    s = wheelbase * math.sin(0.5 * beta)
    if abs(s) >= side:
        raise ValueError(
            f"curvature error beta = {math.degrees(beta):.1f} deg gives an arc radius shorter "
            "than half the wheelbase: check the units (mm) and the side length"
        )
    ed = (side + s) / (side - s)
    radius = math.inf if beta == 0.0 else 0.5 * side / math.sin(0.5 * beta)

    corrected = Geometry(
        wheelbase_mm=wheelbase,
        ksp_right=nominal.ksp_right * 2.0 / (1.0 / ed + 1.0),
        ksp_left=nominal.ksp_left * 2.0 / (ed + 1.0),
    )
    return UmbmarkResult(
        side_mm=side,
        method=method,
        n_cw=len(cw),
        n_ccw=len(ccw),
        x_cg_cw=x_cw,
        y_cg_cw=y_cw,
        x_cg_ccw=x_ccw,
        y_cg_ccw=y_ccw,
        r_cg_cw=r_cw,
        r_cg_ccw=r_ccw,
        e_max_syst=max(r_cw, r_ccw),
        alpha_deg=alpha_deg,
        beta_deg=math.degrees(beta),
        paper_alpha_deg=math.degrees(paper_alpha),
        paper_beta_deg=math.degrees(paper_beta),
        alpha_x_deg=math.degrees(alpha_x),
        alpha_y_deg=math.degrees(alpha_y),
        beta_x_deg=math.degrees(beta_x),
        beta_y_deg=math.degrees(beta_y),
        fit_rms_mm=rms,
        radius_mm=radius,
        ed=ed,
        eb=eb,
        nominal=nominal,
        corrected=corrected,
    )


def _linear(alpha_rad: float, beta_rad: float, side_mm: float, direction: str) -> Point:
    """The first-order centre of gravity of one direction (the paper's model in this frame)."""
    if direction == "cw":
        return -2.0 * side_mm * (alpha_rad + beta_rad), -2.0 * side_mm * (alpha_rad + beta_rad)
    return 2.0 * side_mm * (beta_rad - alpha_rad), 2.0 * side_mm * (alpha_rad - beta_rad)


def reduction(before: UmbmarkResult, after: UmbmarkResult) -> float:
    """E_max,syst before over E_max,syst after (inf when the after figure is exactly 0)."""
    if after.e_max_syst == 0.0:
        return math.inf
    return before.e_max_syst / after.e_max_syst


# --------------------------------------------------------------------------------- reporting


def report_table(before: UmbmarkResult, after: UmbmarkResult) -> str:
    """A plain-text table of the figures before and after the correction."""

    def mm(v: float) -> str:
        return f"{v:12.2f}"

    def deg(v: float) -> str:
        return f"{v:12.4f}"

    def ratio(v: float) -> str:
        return f"{v:12.6f}"

    def radius(v: float) -> str:
        return f"{'inf':>12}" if math.isinf(v) else f"{v / 1000.0:12.2f}"

    rows: list[tuple[str, str, str, str]] = []

    def row(label: str, unit: str, fmt, attr: str) -> None:
        rows.append((label, unit, fmt(getattr(before, attr)), fmt(getattr(after, attr))))

    rows.append(
        ("runs cw / ccw", "", f"{before.n_cw} / {before.n_ccw}", f"{after.n_cw} / {after.n_ccw}")
    )
    row("x_cg,cw", "mm", mm, "x_cg_cw")
    row("y_cg,cw", "mm", mm, "y_cg_cw")
    row("r_cg,cw", "mm", mm, "r_cg_cw")
    row("x_cg,ccw", "mm", mm, "x_cg_ccw")
    row("y_cg,ccw", "mm", mm, "y_cg_ccw")
    row("r_cg,ccw", "mm", mm, "r_cg_ccw")
    row("E_max,syst", "mm", mm, "e_max_syst")
    row("alpha", "deg", deg, "alpha_deg")
    row("beta", "deg", deg, "beta_deg")
    row("R", "m", radius, "radius_mm")
    row("Ed", "", ratio, "ed")
    row("Eb", "", ratio, "eb")
    red = reduction(before, after)
    red_text = "inf" if math.isinf(red) else f"{red:.1f}x"
    rows.append(("reduction E_max,syst", "", "", f"{red_text:>12}"))
    header = ("quantity", "unit", "before", "after")
    lines = tables.render([header, *rows], align="<<>>", rule="line", shared=[(2, 3)],
                          closing_rule=True)
    lines.append(f"side L = {before.side_mm:.0f} mm, method {before.method} / {after.method}")
    geometries = (
        ("odometry, runs before", before.nominal),
        ("corrected, from before", before.corrected),
        ("odometry, runs after ", after.nominal),
        ("corrected, from after ", after.corrected),
    )
    for label, g in geometries:
        c = g.supervisor_constants()
        lines.append(
            f"{label}: wheelbase {g.wheelbase_mm:.3f} mm, ksp_r {g.ksp_right:.9f}, "
            f"ksp_l {g.ksp_left:.9f} mm/count; M axle={c['axle']} ksp_r={c['ksp_r']} "
            f"ksp_l={c['ksp_l']}"
        )
    return "\n".join(lines) + "\n"


def _xy(path: list[Point] | None) -> tuple[list[float], list[float]]:
    """The x and the y values of a polyline, for plotting (none for a run without paths)."""
    pts = path or []
    return [p[0] for p in pts], [p[1] for p in pts]


def _first_with_path(runs: Sequence[RunResult], direction: str) -> RunResult | None:
    for r in runs:
        if r.direction == direction and r.path_true is not None and r.path_odo is not None:
            return r
    return None


def render_report(
    before: UmbmarkResult,
    after: UmbmarkResult,
    runs_before: Sequence[RunResult],
    runs_after: Sequence[RunResult],
    png_path: str | Path,
    title: str = "UMBmark",
) -> Path:
    """Write a PNG: the error clusters before and after the correction (cw and ccw runs, their
    centres of gravity) and, when the runs carry paths, the real and odometry paths of one run
    of each direction. Returns the path written. Uses matplotlib's Agg canvas, no display.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    png_path = Path(png_path)
    paths = {
        d: (_first_with_path(runs_before, d), _first_with_path(runs_after, d)) for d in DIRECTIONS
    }
    have_paths = any(b is not None or a is not None for b, a in paths.values())

    fig = Figure(figsize=(12, 11 if have_paths else 5.8), dpi=100)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2 if have_paths else 1, 2)
    fig.suptitle(title)

    styles = {"cw": ("o", "tab:blue"), "ccw": ("^", "tab:red")}
    for col, (label, res, runs) in enumerate(
        (("before correction", before, runs_before), ("after correction", after, runs_after))
    ):
        ax = fig.add_subplot(grid[0, col])
        for d in DIRECTIONS:
            marker, colour = styles[d]
            pts = [(r.err_x_mm, r.err_y_mm) for r in runs if r.direction == d]
            if pts:
                ax.scatter(*zip(*pts, strict=True), marker=marker, color=colour,
                           alpha=0.6, label=f"{d} runs")
            cx, cy = (res.x_cg_cw, res.y_cg_cw) if d == "cw" else (res.x_cg_ccw, res.y_cg_ccw)
            ax.scatter([cx], [cy], marker="x", s=120, color=colour, linewidths=2.5,
                       label=f"c.g. {d} (r = {math.hypot(cx, cy):.1f} mm)")
        ax.axhline(0.0, color="0.6", linewidth=0.8)
        ax.axvline(0.0, color="0.6", linewidth=0.8)
        ax.set_xlabel("error x (mm)")
        ax.set_ylabel("error y (mm)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{label}: E_max,syst = {res.e_max_syst:.1f} mm")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")

    if have_paths:
        for col, d in enumerate(DIRECTIONS):
            ax = fig.add_subplot(grid[1, col])
            run_b, run_a = paths[d]
            if run_b is not None:
                ax.plot(*_xy(run_b.path_odo), color="0.2", linestyle="--",
                        zorder=3, label="odometry (believed)")
                ax.plot(*_xy(run_b.path_true), color="tab:orange",
                        label=f"true, before (run {run_b.index})")
            if run_a is not None:
                if run_b is None:
                    ax.plot(*_xy(run_a.path_odo), color="0.2", linestyle="--",
                            zorder=3, label="odometry (believed)")
                ax.plot(*_xy(run_a.path_true), color="tab:green",
                        label=f"true, after (run {run_a.index})")
            ax.scatter([0.0], [0.0], marker="s", color="k", label="start")
            ax.set_xlabel("x (mm)")
            ax.set_ylabel("y (mm)")
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title(f"{d} run paths")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8, loc="best")

    fig.tight_layout()
    png_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, format="png")
    return png_path
