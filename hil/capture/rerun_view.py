"""Write a recording as a rerun .rrd file (saved to disk: no viewer is spawned, no socket opened).

Entities, on the timeline "virtual_time" (duration since 0, simulator) or "wall_time"
(timestamp, serial ports), and on no other (rerun's own wall-clock `log_time` is turned off:
it would be the time of the conversion):
  nodes/<n>/speed/setpoint, nodes/<n>/speed/measured, nodes/<n>/speed/plant   mm/s
  nodes/<n>/pwm (duty 0..1), nodes/<n>/current/measured|plant (mA), nodes/<n>/status,
  nodes/<n>/led/led1|led2, nodes/<n>/debug/<var>; setpoints, PWM and LEDs (run_data.STEPS)
  are drawn as steps (a static SeriesLines with StepAfter) held to the end of the recording
  packets (a text log of every decoded packet and error), log (firmware log lines)
  robot/position/<source> (a point moving in time), robot/pose/<source> (an arrow along the
  heading, when the source has one), robot/path/<source> (the line strip so far, redrawn every
  second of the timeline), for the sources truth, odometry and pose (run_data.py), in mm in the
  field frame; robot/field/cells (the field map's known cells as 10 cm boxes in the same
  frame, coloured by value, the value as label); robot/map (the field map as an image, one
  pixel per cell, the field's first row on top).
Rerun's 2-D views draw +y downwards: the field appears mirrored top to bottom against the
PNG plots (the coordinates shown are the field's own).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from hil import pins
from hil.capture.run_data import STEPS, RunData, Series

APPLICATION_ID = "dsnavcon_hil"

# Series name in RunData -> entity path under nodes/<n>/.
_ENTITIES = {
    "setpoint": "speed/setpoint",
    "measured": "speed/measured",
    "plant_speed": "speed/plant",
    "current": "current/measured",
    "plant_current": "current/plant",
    "pwm": "pwm",
    "status": "status",
    **{led: f"led/{led}" for led in pins.LEDS},
}

# A cell value (seed: 0 unknown, 1-10 visits, 11 obstacle, 12-14 targets) -> RGB.
_MAP_COLOURS = np.zeros((16, 3), dtype=np.uint8)
_MAP_COLOURS[0] = (30, 30, 30)
for _n in range(1, 11):
    _MAP_COLOURS[_n] = (40, 60 + 19 * _n, 40)
_MAP_COLOURS[11] = (200, 40, 40)
_MAP_COLOURS[12] = (240, 200, 40)
_MAP_COLOURS[13] = (40, 160, 240)
_MAP_COLOURS[14] = (200, 80, 240)
_MAP_COLOURS[15] = (255, 255, 255)


# Robot paths: the truth blue, the odometry orange, an unnamed pose grey-blue.
_PATH_COLOURS = {"truth": (40, 120, 220), "odometry": (240, 140, 30), "pose": (120, 160, 200)}
ARROW_MM = 150.0  # length of the heading arrow of the current pose
PATH_EVERY_NS = 1_000_000_000
PATH_POINTS = 1000


def map_image(grid: np.ndarray) -> np.ndarray:
    """RGB image of a field map (one pixel per cell, row 0 at the top)."""
    return _MAP_COLOURS[np.clip(grid, 0, 15)]


def _timeline(rd: RunData) -> str:
    return "virtual_time" if rd.clock == "virtual" else "wall_time"


def _time_column(rd: RunData, t_ns: list[int]) -> rr.TimeColumn:
    t = np.asarray(t_ns, dtype=np.int64)
    if rd.clock == "virtual":
        return rr.TimeColumn("virtual_time", duration=t.astype(np.float64) / 1e9)
    return rr.TimeColumn("wall_time", timestamp=t.astype("datetime64[ns]"))


def _set_time(rec: rr.RecordingStream, rd: RunData, t_ns: int) -> None:
    if rd.clock == "virtual":
        rec.set_time("virtual_time", duration=t_ns / 1e9)
    else:
        rec.set_time("wall_time", timestamp=np.datetime64(t_ns, "ns"))


def _scalars(rec: rr.RecordingStream, rd: RunData, entity: str, s: Series) -> None:
    if s.t:
        rec.send_columns(
            entity,
            indexes=[_time_column(rd, s.t)],
            columns=rr.Scalars.columns(scalars=np.asarray(s.v, dtype=np.float64)),
        )


def write_rrd(rd: RunData, out: str | Path, *, recording_id: str = "dsnavcon-capture") -> None:
    """Write RunData as a rerun recording file."""
    # A fixed recording id keeps the output of one input the same from run to run.
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id, send_properties=False)
    # Only the recording's own timeline: no wall-clock `log_time` of when this file was made,
    # and no time left set on this thread by an earlier file of the same recording id.
    rr.set_log_time_enabled(False, recording=rec)
    rec.reset_time()
    rec.save(str(out))
    for node, series in sorted(rd.nodes.items()):
        for name, s in sorted(series.items()):
            entity = f"nodes/{node}/{_ENTITIES.get(name, name)}"
            if name in STEPS:
                # A step is a step: the value holds until the next sample, then jumps.
                rec.log(entity, rr.SeriesLines(interpolation_mode="StepAfter"), static=True)
                s = rd.held(s)
            _scalars(rec, rd, entity, s)
    groups: dict[tuple[str, str], tuple[list[int], list[str]]] = {}
    for t, level, text, entity in rd.texts:
        ts, xs = groups.setdefault((entity, level), ([], []))
        ts.append(t)
        xs.append(text)
    for (entity, level), (ts, xs) in sorted(groups.items()):
        rec.send_columns(
            entity,
            indexes=[_time_column(rd, ts)],
            columns=rr.TextLog.columns(text=xs, level=[level] * len(xs)),
        )
    for source, (px, py) in sorted(rd.paths.items()):
        if px.t:
            _robot_path(rec, rd, source, px, py, rd.headings.get(source))
    placed = rd.field_extent()
    if placed is not None:
        grid, x0, y0 = placed
        _set_time(rec, rd, rd.map_time)
        rec.log("robot/map", rr.Image(map_image(grid)))
        rec.log("robot/field/cells", map_cells(grid, x0, y0))
    rec.flush()
    rec.disconnect()


def _robot_path(rec: rr.RecordingStream, rd: RunData, source: str, px: Series, py: Series,
                heading: Series | None) -> None:
    colour = _PATH_COLOURS.get(source, (200, 200, 200))
    pts = np.column_stack([px.v, py.v]).astype(np.float32)
    index = [_time_column(rd, px.t)]
    rec.send_columns(
        f"robot/position/{source}",
        indexes=index,
        columns=rr.Points2D.columns(positions=pts, colors=[colour] * len(pts)),
    )
    if heading is not None and len(heading.t) == len(px.t):
        theta = np.radians(np.asarray(heading.v, dtype=np.float64))
        vectors = (ARROW_MM * np.column_stack([np.cos(theta), np.sin(theta)])).astype(np.float32)
        rec.send_columns(
            f"robot/pose/{source}",
            indexes=index,
            columns=rr.Arrows2D.columns(origins=pts, vectors=vectors, colors=[colour] * len(pts)),
        )
    # The path so far, every second of the timeline (thinned to PATH_POINTS points), and the
    # whole path at its last point.
    t = np.asarray(px.t, dtype=np.int64)
    ends = np.searchsorted(t, np.arange(t[0] + PATH_EVERY_NS, t[-1], PATH_EVERY_NS),
                           side="right").tolist()
    step = max(1, -(-len(pts) // PATH_POINTS))
    for end in ends:
        if end >= 2:
            _set_time(rec, rd, int(t[end - 1]))
            strip = np.concatenate([pts[: end - 1 : step], pts[end - 1 : end]])
            rec.log(f"robot/path/{source}", rr.LineStrips2D([strip], colors=[colour]))
    _set_time(rec, rd, int(t[-1]))
    rec.log(f"robot/path/{source}", rr.LineStrips2D([pts], colors=[colour]))


def map_cells(grid: np.ndarray, x0_mm: float, y0_mm: float, cell_mm: float = 100.0) -> rr.Boxes2D:
    """The known cells of an unwrapped field map as boxes in the field frame (mm)."""
    rows, cols = np.nonzero(grid)
    values = grid[rows, cols]
    centres = np.column_stack([x0_mm + (cols + 0.5) * cell_mm, y0_mm + (rows + 0.5) * cell_mm])
    return rr.Boxes2D(
        centers=centres.astype(np.float32),
        half_sizes=np.full((len(values), 2), cell_mm / 2, dtype=np.float32),
        colors=_MAP_COLOURS[values],
        labels=[_cell_label(int(v)) for v in values],
        show_labels=False,
        draw_order=-1.0,
    )


def _cell_label(v: int) -> str:
    if 1 <= v <= 10:
        return f"{v} visit" + ("s" if v > 1 else "")
    return {11: "obstacle", 12: "target A", 13: "target B", 14: "target C"}.get(v, str(v))
