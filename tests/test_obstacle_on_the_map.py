"""Where dsODO puts an obstacle on its field map: ROBOT_SENSOR_AHEAD_MM in front of the robot
along its heading (docs/dsodo.md "Sequencer", "The field map"), in the cell of
(x + d cos theta, y + d sin theta), the pose being the one of the cycle that first sees the
sensor high. Measured at a heading where the two projections differ: driving along +Y."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from hil.robot.driver import OP_EQ, RobotDriver

DSODO = Path(__file__).resolve().parent.parent / "firmware" / "dsodo"


def define(header: str, name: str) -> int:
    m = re.search(rf"#define {name} (\d+)", (DSODO / header).read_text())
    assert m, f"{header} no longer defines {name}"
    return int(m[1])


AHEAD_MM = define("robot.h", "ROBOT_SENSOR_AHEAD_MM")
CELL_MM = define("fieldmap.h", "MAP_CELL_MM")
SIZE = define("fieldmap.h", "MAP_SIZE")
OBSTACLE = 11  # MAP_OBSTACLE (fieldmap.h)
# the pose is read at the 10 ms check after the detecting cycle: at 200 mm/s it has moved
# at most 2 mm on, so a point this far inside its cell is in that cell either way
MARGIN_MM = 5


def cell(x_mm: float, y_mm: float) -> tuple[int, int]:
    """The map index (row = y, column = x) of a point, as fieldmap.h normalises it."""
    return (math.floor(y_mm / CELL_MM) + SIZE) % SIZE, (math.floor(x_mm / CELL_MM) + SIZE) % SIZE


def inside(v_mm: float) -> float:
    """How far a coordinate is from its cell's nearest edge."""
    r = v_mm % CELL_MM
    return min(r, CELL_MM - r)


@pytest.fixture
def robot():
    with RobotDriver.start("robot") as r:
        r.wait_ready()
        yield r


def test_an_obstacle_goes_on_the_map_ahead_of_the_robot_along_its_heading(robot):
    # to x = 45 mm (the middle of column 0), then turn to +Y: heading 90, cos 0, sin 1
    robot.send("go_distance", distance=50)
    robot.run_ms(100)
    robot.wait_var("arrived", OP_EQ, 1, 5_000, "arrival of D 50")
    robot.send("set_heading", heading=90)
    robot.run_ms(5000)
    x, _, theta = robot.pose()
    assert theta == pytest.approx(90, abs=1.5)
    robot.place_obstacle(x, 1150, 80)
    robot.send("run_free", speed=200)
    robot.wait_var("obstacle", OP_EQ, 1, 10_000, "the obstacle seen")
    x, y = robot.odo.read_var("x_mm"), robot.odo.read_var("y_mm")
    th = math.radians(robot.odo.read_var("theta_d10") / 10)
    ahead = (x + AHEAD_MM * math.cos(th), y + AHEAD_MM * math.sin(th))
    mirrored = (x + AHEAD_MM * math.sin(th), y + AHEAD_MM * math.cos(th))
    assert min(inside(ahead[0]), inside(ahead[1])) > MARGIN_MM, \
        f"the test's geometry: {ahead} is too close to a cell edge to tell its cell"
    assert cell(*ahead) != cell(*mirrored), "the test's geometry: the two projections agree"
    robot.run_ms(200)
    grid = robot.field_map()
    marked = [tuple(int(i) for i in rc) for rc in np.argwhere(grid == OBSTACLE)]
    assert marked == [cell(*ahead)], (
        f"obstacle cells (row, column) {marked}; seen at pose ({x}, {y}, "
        f"{math.degrees(th):.1f} deg): {AHEAD_MM} mm ahead is {ahead} in cell {cell(*ahead)}"
        + (" - the marked one is where sin and cos swapped put it"
           if marked == [cell(*mirrored)] else ""))
