"""A static summary plot of a recording (matplotlib, PNG): speeds, PWM, current, status, path."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display, no GUI toolkit

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hil import pins
from hil.capture.rerun_view import map_image  # noqa: E402
from hil.capture.run_data import STEPS, RunData, Series  # noqa: E402


def _x(rd: RunData, s: Series) -> np.ndarray:
    return (np.asarray(s.t, dtype=np.int64) - rd.t_start) / 1e9


def _drawstyle(name: str) -> str:
    """Steps for a quantity that holds its value (run_data.STEPS), lines for samples."""
    return "steps-post" if name in STEPS else "default"


def write_png(rd: RunData, out: str | Path, *, title: str = "") -> None:
    """Write the summary figure (summary_figure) as a PNG."""
    fig = summary_figure(rd, title=title)
    fig.savefig(out, dpi=90)
    plt.close(fig)


def summary_figure(rd: RunData, *, title: str = ""):
    """The summary figure: one column per aspect, one line per node."""
    has_place = bool(rd.paths) or rd.field_map is not None
    fig, axes = plt.subplots(2, 3 if has_place else 2, figsize=(15 if has_place else 11, 7.5))
    ax_speed, ax_pwm = axes[0][0], axes[0][1]
    ax_current, ax_status = axes[1][0], axes[1][1]
    for node in sorted(rd.nodes):
        d = rd.nodes[node]
        for name, style in (("setpoint", "--"), ("measured", "-"), ("plant_speed", ":")):
            if name in d and d[name].t:
                s = rd.held(d[name]) if name in STEPS else d[name]
                ax_speed.plot(_x(rd, s), s.v, style, drawstyle=_drawstyle(name),
                              label=f"{node} {name}")
        if "pwm" in d:
            s = rd.held(d["pwm"])
            ax_pwm.plot(_x(rd, s), s.v, drawstyle=_drawstyle("pwm"), label=node)
        for name in ("current", "plant_current"):
            if name in d:
                ax_current.plot(_x(rd, d[name]), d[name].v, label=f"{node} {name}")
        if "debug/status" in d:
            st = d["debug/status"]
            ax_status.plot(_x(rd, st), st.v, drawstyle="steps-post", label=f"{node} status var")
        if "status" in d:
            ax_status.plot(_x(rd, d["status"]), d["status"].v, "o", label=f"{node} e reply")
        for led, off in zip(pins.LEDS, (0.0, 0.1), strict=True):
            if led in d:
                s = rd.held(d[led])
                ax_pwm.plot(
                    _x(rd, s),
                    np.asarray(s.v) * 0.2 + 1.05 + off,
                    drawstyle=_drawstyle(led),
                    lw=0.8,
                    label=f"{node} {led.upper()} (1.05 + 0.2 x level)",
                )
    ax_speed.set(title="speed: setpoint vs measured", xlabel="time [s]", ylabel="mm/s")
    ax_pwm.set(title="PWM duty (0.5 = stop) and LEDs", xlabel="time [s]", ylabel="duty")
    ax_current.set(title="motor current", xlabel="time [s]", ylabel="mA")
    ax_status.set(title="status (e replies)", xlabel="time [s]", ylabel="code")
    if has_place:
        ax_path, ax_map = axes[0][2], axes[1][2]
        for source, (px, py) in sorted(rd.paths.items()):
            ax_path.plot(px.v, py.v, label=source)
        ax_path.set(title="robot path", xlabel="x [mm]", ylabel="y [mm]", aspect="equal")
        placed = rd.field_extent()
        if placed is not None:
            # Unwrapped into the field frame (mm), y up like the path beside it.
            grid, x0, y0 = placed
            n_y, n_x = grid.shape
            ax_map.imshow(map_image(grid), interpolation="nearest", origin="lower",
                          extent=(x0, x0 + 100 * n_x, y0, y0 + 100 * n_y))
        ax_map.set(title="field map (50x50, 10 cm cells)", xlabel="x [mm]", ylabel="y [mm]")
        for ax in (ax_path,):
            if ax.lines:
                ax.legend(fontsize=7)
    for ax in (ax_speed, ax_pwm, ax_current, ax_status):
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)
    fig.suptitle(title or "dsNavCon capture summary")
    fig.tight_layout()
    return fig
