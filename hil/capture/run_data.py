"""Time series of a recording, gathered for viewing (rerun) and the summary plot.

Motor controllers are named "mc<ID>" (the packet's ID character); a producer's pin, PWM, plant
and debug channels use the same names. Sources, per node:
  setpoint   `W` requests to the node (a broadcast `W` counts for every controller seen);
  measured   `A` / `V` replies, and the plant's speed_mm_s when the capture has it;
  current    `A` / `C` replies, and the plant's current_ma;
  status     `e` replies;  PWM: /node/<n>/pwm;  LEDs: pin events of led1/led2 (the rig's
             names; LED1/LED2 read the same).
The robot paths: "odometry" from the supervisor's `A` replies (x, y, theta), or from
/robot/pose/odometry when the capture has it (the same records, written by the producer);
"truth" from /robot/pose/truth; "pose" from /robot/pose (older captures, source unsaid). The
field map from /robot/map or the supervisor's `$` replies (one row each, 50 nibbles, low nibble
first), with the shifts that place it in the field when either carries them (`field_extent`).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hil import pins
from hil.capture import reading
from hil.capture.recorder import RUN_METADATA
from protocol.directions import REPLY, REQUEST

MAP_SIZE = 50
CELL_MM = 100.0


@dataclass
class Series:
    """(time ns, value) samples of one quantity."""

    t: list[int] = field(default_factory=list)
    v: list[float] = field(default_factory=list)

    def add(self, t: int, v: float) -> None:
        """Append one sample."""
        self.t.append(t)
        self.v.append(v)


# Quantities that hold their value until the next sample (a setpoint, a duty, a pin level):
# drawn as steps, held to the end of the recording.
STEPS = ("setpoint", "pwm", *pins.LEDS)


@dataclass
class RunData:
    """Everything the viewers draw, in ns since the recording's time origin."""

    clock: str
    t_start: int
    t_end: int
    nodes: dict[str, dict[str, Series]] = field(default_factory=lambda: defaultdict(dict))
    # "odometry", "truth", "pose" (see the module docstring): x and y series in mm ...
    paths: dict[str, tuple[Series, Series]] = field(default_factory=dict)
    # ... and the heading (degrees, counter-clockwise) at the same times, when known.
    headings: dict[str, Series] = field(default_factory=dict)
    field_map: np.ndarray | None = None  # [y][x] as the supervisor stores it (wrapped)
    map_time: int = 0
    map_shift: tuple[int, int] | None = None  # (x_shift, y_shift): the field's first column/row
    # (t, level, text, entity): decoded packets go to "packets", log lines and verdicts to "log".
    texts: list[tuple[int, str, str, str]] = field(default_factory=list)

    def path_point(
        self, source: str, t: int, x: float, y: float, theta: float | None = None
    ) -> None:
        """Append one point to a robot path (and its heading in degrees, when given)."""
        if source not in self.paths:
            self.paths[source] = (Series(), Series())
        px, py = self.paths[source]
        px.add(t, x)
        py.add(t, y)
        if theta is not None:
            self.headings.setdefault(source, Series()).add(t, theta)

    def field_extent(self) -> tuple[np.ndarray, float, float] | None:
        """The field map unwrapped into the field frame: (grid [y][x], x0_mm, y0_mm) with cell
        [j][i] covering x0 + 100 i .. x0 + 100 (i + 1), y0 + 100 j ..; None without a map."""
        if self.field_map is None:
            return None
        return unwrap_map(self.field_map, self.map_shift)

    def held(self, s: Series) -> Series:
        """A step quantity's samples with its last value held to the end of the recording."""
        if not s.t or s.t[-1] >= self.t_end:
            return s
        return Series(s.t + [self.t_end], s.v + s.v[-1:])

    def series(self, node: str, name: str) -> Series:
        """The series `name` of `node`, created when first asked for."""
        d = self.nodes[node]
        if name not in d:
            d[name] = Series()
        return d[name]


def load(path: str | Path) -> RunData:
    """Read a recording into RunData."""
    meta = reading.metadata(path).get(RUN_METADATA, {})
    t0, t1 = reading.time_range(path)
    rd = RunData(clock=meta.get("clock", "virtual"), t_start=t0, t_end=t1)
    mc_nodes: set[str] = set()
    broadcast_w: list[tuple[int, float]] = []
    map_rows: dict[int, bytes] = {}
    for row in reading.rows(path):
        o = row.obj
        if row.kind == "error":
            rd.texts.append(
                (
                    row.t_ns,
                    "ERROR",
                    f"{row.bus}/{row.direction} @{o['offset']} {o['code']} {o['name']}",
                    "packets",
                )
            )
            continue
        name = row.topic.rsplit("/", 1)[-1]
        rd.texts.append(
            (
                row.t_ns,
                "INFO",
                f"{row.bus}/{row.direction} {o['id']}{o['cmd']} {name} {o['data']}",
                "packets",
            )
        )
        if row.kind != "packet":
            continue
        node_kind = row.node
        if node_kind == "mc":
            node = f"mc{o['id']}"
            if row.direction == REQUEST:
                if o["cmd"] == "W":
                    if o["id"] == "0":
                        broadcast_w.append((row.t_ns, o["speed"]))
                    else:
                        rd.series(node, "setpoint").add(row.t_ns, o["speed"])
                        mc_nodes.add(node)
                continue
            mc_nodes.add(node)
            if "speed" in o:
                rd.series(node, "measured").add(row.t_ns, o["speed"])
            if "current" in o:
                rd.series(node, "current").add(row.t_ns, o["current"])
            if o["cmd"] == "e":
                rd.series(node, "status").add(row.t_ns, o["status"])
        elif node_kind == "supervisor" and row.direction == REPLY:
            if "x" in o and "y" in o:
                rd.path_point("odometry", row.t_ns, o["x"], o["y"], o.get("theta"))
            if "cells" in o and "row" in o:
                map_rows[int(o["row"])] = bytes.fromhex(o["cells"])
                rd.map_time = row.t_ns
                if "x_shift" in o and "y_shift" in o:
                    rd.map_shift = (int(o["x_shift"]), int(o["y_shift"]))
    for t, v in broadcast_w:
        for node in mc_nodes:
            rd.series(node, "setpoint").add(t, v)
    for node in rd.nodes:
        s = rd.nodes[node].get("setpoint")
        if s:
            order = np.argsort(s.t, kind="stable")
            s.t = [s.t[i] for i in order]
            s.v = [s.v[i] for i in order]
    _board_channels(path, rd)
    if map_rows and rd.field_map is None:
        rd.field_map = _map_from_rows(map_rows)
    return rd


def unwrap_map(
    grid: np.ndarray, shift: tuple[int, int] | None, cell_mm: float = CELL_MM
) -> tuple[np.ndarray, float, float]:
    """A supervisor's field map ([y][x] array indices, wrapping) as a picture of the field.

    A point's cell is (floor(mm / 100) + 50) mod 50 (firmware/dsodo/fieldmap.h); `shift` is
    the array index of the field's first column and row (the `$` reply's x_shift, y_shift).
    The robot starts at the origin, so the field's first column is the relative cell
    shift - 50 (or 0 when the shift is 0). Without a shift the map is drawn from (0, 0).
    """
    n_y, n_x = grid.shape
    if shift is None:
        return grid, 0.0, 0.0
    x_shift, y_shift = shift
    field_grid = np.roll(grid, (-y_shift, -x_shift), axis=(0, 1))
    x0 = (x_shift - n_x if x_shift else 0) * cell_mm
    y0 = (y_shift - n_y if y_shift else 0) * cell_mm
    return field_grid, float(x0), float(y0)


def _map_from_rows(rows: dict[int, bytes]) -> np.ndarray:
    grid = np.zeros((MAP_SIZE, MAP_SIZE), dtype=np.uint8)
    for r, cells in rows.items():
        if 0 <= r < MAP_SIZE:
            for i, b in enumerate(cells[: MAP_SIZE // 2]):
                grid[r, 2 * i] = b & 0x0F
                grid[r, 2 * i + 1] = b >> 4
    return grid


def _board_channels(path: str | Path, rd: RunData) -> None:
    def wanted(c) -> bool:
        t = c.topic
        return t.startswith(("/node/", "/robot/pose")) or t in ("/robot/map", "/log", "/verdict")

    def led_pins(topic: str) -> tuple[bytes, ...] | None:
        # Only the LED pins are drawn; a heartbeat pin's 2000 changes a second are skipped
        # before they are decoded.
        return (b'"pin":"led', b'"pin":"LED') if topic.endswith("/pins") else None

    recorded_odometry = False
    for topic, _meta, t, o in reading.iter_messages(path, wanted, led_pins):
        if topic.startswith("/robot/pose"):
            source = o.get("source") or ("pose" if topic == "/robot/pose" else topic[12:])
            if source == "odometry" and not recorded_odometry:
                # The producer's own odometry records replace those gathered from `A` replies.
                recorded_odometry = True
                rd.paths.pop("odometry", None)
                rd.headings.pop("odometry", None)
            rd.path_point(source, t, o["x_mm"], o["y_mm"], o.get("theta_deg"))
        elif topic == "/robot/map":
            cells = o["cells"]
            grid = np.array([int(c, 16) for c in cells], dtype=np.uint8)
            rd.field_map = grid.reshape(o["height"], o["width"])
            rd.map_time = t
            if "x_shift" in o and "y_shift" in o:
                rd.map_shift = (int(o["x_shift"]), int(o["y_shift"]))
        elif topic == "/log":
            level = {0: "TRACE", 1: "DEBUG", 2: "INFO", 3: "WARN", 4: "ERROR", 5: "ERROR"}[
                o["level"]
            ]
            rd.texts.append(
                (t, level, f"{o['name']}: {o['message']}" if o["name"] else o["message"], "log")
            )
        elif topic == "/verdict":
            level = "INFO" if o["verdict"] in ("pass", "skip") else "ERROR"
            rd.texts.append(
                (t, level, f"verdict {o['name']}: {o['verdict']} {o.get('detail', '')}", "log")
            )
        elif topic.endswith("/pwm"):
            rd.series(o["node"], "pwm").add(t, o["duty"])
        elif topic.endswith("/pins"):
            pin = pins.canonical(o["pin"])
            if pin in pins.LEDS:
                rd.series(o["node"], pin).add(t, o["level"])
        elif topic.endswith("/plant"):
            if "speed_mm_s" in o:
                rd.series(o["node"], "plant_speed").add(t, o["speed_mm_s"])
            if "current_ma" in o:
                rd.series(o["node"], "plant_current").add(t, o["current_ma"])
        elif topic.endswith("/debug"):
            for k, v in o.items():
                if k != "node":
                    rd.series(o["node"], f"debug/{k}").add(t, v)
    rd.texts.sort(key=lambda x: x[0])
