"""UMBmark on the whole simulated robot (hil umbmark, docs/umbmark.md): the correction that
dsODO is given over telemetry shrinks the systematic error at least tenfold, on the documented
robot and on robots whose errors are drawn at random (seeded)."""

from __future__ import annotations

import json
import random
import subprocess
import sys

import pytest

from hil.robot.umbmark_run import Campaign, square, umbmark

MIN_REDUCTION = 10.0
# UMBmark measures the robot's geometry, which the MCUs' time model does not change: the
# campaigns run in zero time, twice as fast (the demo's square runs timed).
TIMING = "zero"


def test_the_square_is_four_legs_with_a_turn_at_each_corner():
    cw = square("cw", 4000)
    assert [(s.primitive, s.p1, s.p2) for s in cw] == [
        ("P", 4000, 0), ("T", 4000, -4000), ("P", 4000, -4000), ("T", 0, -4000),
        ("P", 0, -4000), ("T", 0, 0), ("P", 0, 0)]
    assert [(s.p1, s.p2) for s in square("ccw", 1000)][1] == (1000, 1000)


def test_umbmark_corrects_the_documented_robot_at_least_tenfold():
    out = umbmark(Campaign(robot="rino_umbmark", runs=5, seed=1, timing=TIMING))
    assert out.before.e_max_syst > 1000, "the documented robot's error is large"
    assert out.reduction >= MIN_REDUCTION, (out.before.e_max_syst, out.after.e_max_syst)
    # what it found is what the robot file says (fixtures/robots/rino_umbmark.toml)
    assert out.before.corrected.wheelbase_mm == pytest.approx(188.0, rel=0.002)
    assert out.before.ed == pytest.approx(58.2 / 57.8, rel=2e-4)


@pytest.mark.parametrize("draw", [11, 12])
def test_umbmark_corrects_robots_with_random_errors_at_least_tenfold(draw):
    rng = random.Random(draw)
    nominal_d, nominal_b = 58.0, 185.2
    overrides = (("wheel_diameter_left_mm", nominal_d * (1 + rng.uniform(-0.005, 0.005))),
                 ("wheel_diameter_right_mm", nominal_d * (1 + rng.uniform(-0.005, 0.005))),
                 ("wheelbase_mm", nominal_b * (1 + rng.choice((-1, 1)) * rng.uniform(0.005,
                                                                                   0.02))))
    out = umbmark(Campaign(robot="rino_umbmark", runs=3, seed=draw, overrides=overrides,
                            timing=TIMING))
    assert out.reduction >= MIN_REDUCTION, (dict(overrides), out.before.e_max_syst,
                                             out.after.e_max_syst)


def test_timing_applies_to_every_node_and_a_bad_one_is_refused():
    assert {n.timing for n in Campaign(timing="zero").bench_for(3).nodes} == {"zero"}
    assert {n.timing for n in Campaign(timing="timed").bench_for(3).nodes} == {"timed"}
    with pytest.raises(ValueError, match="timing 'fast'"):
        Campaign(timing="fast").check()


def test_hil_umbmark_writes_its_report(tmp_path):
    out = tmp_path / "umb"
    r = subprocess.run([sys.executable, "-m", "hil.cli", "umbmark", "--side", "1000",
                        "--runs", "1", "-o", str(out)], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    assert "E_max,syst" in r.stdout
    assert (out / "report.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    runs = json.loads((out / "runs.json").read_text())
    assert len(runs["runs"]) == 4 and set(runs["loaded"]) == {"axle", "ksp_r", "ksp_l"}
    assert "E_max,syst" in (out / "report.txt").read_text()


@pytest.mark.parametrize("args,what", [
    (["--side", "100"], "side 100 mm"),
    (["--runs", "0"], "runs 0"),
    (["--robot", "nosuch"], "nosuch"),
])
def test_hil_umbmark_refuses_bad_input(args, what, tmp_path):
    r = subprocess.run([sys.executable, "-m", "hil.cli", "umbmark", "-o", str(tmp_path / "u"),
                        *args], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert what in r.stderr
    assert not (tmp_path / "u").exists(), "nothing is written for a refused campaign"
