"""Counts to millimetres from one place, and the supervisor's odometry against the plant's
encoder aligned on the heartbeat sample the firmware's counts stop at (hil/odometry.py)."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import pytest

from hil import fixtures
from hil.emulators.supervisor_bus import Transaction
from hil.odometry import (
    FIRMWARE_TURNAROUND_NS,
    compare_odometry,
    counts_to_mm,
    mm_per_count,
    sample_edge_ns,
)
from hil.plant import PlantParams
from hil.report import Limits
from hil.targets.motor_controller import MotorController
from hil.targets.rig import Rig
from protocol import BYTE_NS
from protocol.nodes import mc as cmds
from protocol.packet import Packet

ROOT = Path(__file__).resolve().parent.parent
MS = 1_000_000
LEAD = 20_000  # the heartbeat's rising edge, 20 µs before each millisecond
A_REPLY_NS = 13 * int(BYTE_NS)  # an `A` reply (13 bytes) at 57600 baud


def test_mm_per_count_is_the_rino_wheel_from_its_plant_parameters() -> None:
    assert mm_per_count() == pytest.approx(math.pi * 58 / (300 * 4 * 30), rel=1e-12)
    assert mm_per_count("rino") == PlantParams.load("rino").mm_per_count
    assert round(mm_per_count(), 9) == 0.005061455
    assert counts_to_mm(-36_000) == pytest.approx(-math.pi * 58)  # one wheel turn backwards


def test_the_firmwares_default_kvel_uses_the_same_mm_per_count() -> None:
    header = (ROOT / "firmware" / "dspid" / "speed.h").read_text()
    (pm,) = re.findall(r"#define SPEED_RINO_PM_PER_COUNT (\d+)LL", header)
    assert int(pm) == round(mm_per_count("rino") * 1e9)


def test_the_plant_and_the_robot_file_agree_on_the_wheel() -> None:
    robot = tomllib.loads((fixtures.directory("robots") / "rino.toml").read_text())
    assert PlantParams.load("rino").wheel_diameter_mm == robot["nominal"]["wheel_diameter_mm"]


def _read(end_ns: int, reply_start_ns: int) -> Transaction:
    tr = Transaction(cmds.ReadAll().packet("1"), 0, True)
    tr.end_ns = end_ns
    tr.reply_packet = Packet("1", "A", bytes(8))
    tr.reply_ns = reply_start_ns + A_REPLY_NS
    return tr


def test_a_reply_taken_before_the_next_beat_stops_at_the_beat_before_the_request() -> None:
    # request ends at 690.868 ms, the reply starts 17 µs later: the 689.980 ms beat
    edge = sample_edge_ns(_read(690_868_055, 690_885_055), A_REPLY_NS, LEAD)
    assert edge == 691 * MS - MS - LEAD


def test_a_reply_taken_after_a_beat_stops_at_that_beat() -> None:
    # the main loop was busy: the reply starts 141 µs after the request, past the 1420.980 beat
    edge = sample_edge_ns(_read(1_420_868_055, 1_421_009_000), A_REPLY_NS, LEAD)
    assert edge == 1421 * MS - LEAD
    # a reply that starts within the turnaround after a beat was taken before it
    late = 1421 * MS - LEAD + FIRMWARE_TURNAROUND_NS - 1
    assert sample_edge_ns(_read(1_420_868_055, late), A_REPLY_NS, LEAD) == 1420 * MS - LEAD


@pytest.mark.needs("plant")
def test_the_odometry_matches_the_encoder_at_the_sample_not_at_the_read(
        rig: Rig, mc: MotorController, limits: Limits) -> None:
    tol = limits["closed_loop"]["odometry_error"]
    rig.set_speed(mc, 250)
    rig.run_ms(400)
    errors, naive = [], []
    for k in range(40):
        rig.run_ms(3)  # moments between, during and just after the 10 ms polls
        if k == 20:
            mc.read_counts()  # a P between the polls counts too
        c = compare_odometry(mc)
        errors.append(c.error_counts)
        naive.append(mc.line.counts_total - mc.plant.encoder.counts_out)
        end, reply = c.read.end_ns, c.read.reply_ns
        assert end is not None and reply is not None and end - MS < c.sample_ns < reply
    assert all(tol.check(e) for e in errors), (errors, tol.describe())
    # Against the encoder now the odometry lacks 4..13 ms of travel (49 counts/ms here).
    assert min(abs(n) for n in naive) > 10 * max(abs(tol.low or 0), abs(tol.high or 0))
    assert c.error_mm == pytest.approx(c.error_counts * mm_per_count("rino"))


@pytest.mark.needs("plant")
@pytest.mark.rig(poll=False)
def test_there_is_nothing_to_compare_before_the_first_read(rig: Rig, mc: MotorController) -> None:
    with pytest.raises(ValueError, match="has not answered an A or P yet"):
        compare_odometry(mc)
    mc.read_counts()
    assert compare_odometry(mc).error_counts == 0  # at rest
