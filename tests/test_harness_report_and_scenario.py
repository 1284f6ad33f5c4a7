"""Limits, records, the report table, step-response figures and scenario files."""

from __future__ import annotations

import json
import math

import pytest

from hil.report import Limit, Limits, Measurement, Record, load_limit_file, render_table
from hil.scenario import KEYWORDS, Scenario, ScenarioError, crossing_time, step_figures


def ramp_trace(v0, v1, slope_mm_s2, overshoot=0.0, t_step=100.0, end=1500.0, dt=10.0):
    """A speed that ramps from v0 to v1 at a known slope, then rings down to v1."""
    t, v = [], []
    ramp_ms = abs(v1 - v0) / slope_mm_s2 * 1000.0
    x = 0.0
    while x <= end:
        if x < t_step:
            y = v0
        elif x < t_step + ramp_ms:
            y = v0 + (v1 - v0) * (x - t_step) / ramp_ms
        else:
            after = x - t_step - ramp_ms
            y = v1 + overshoot * (v1 - v0) * math.exp(-after / 50.0) * math.cos(after / 40.0)
        t.append(x)
        v.append(y)
        x += dt
    return t, v


def test_step_figures_measure_a_known_ramp_slope():
    t, v = ramp_trace(50, 300, 1000.0)
    fig = step_figures(t, v, t_step=100.0, v0=50, v1=300, band=10.0)
    assert fig["slope"] == pytest.approx(1000.0, rel=1e-6)
    assert fig["overshoot"] == 0.0
    assert fig["steady_state_error"] == pytest.approx(0.0, abs=1e-9)
    # The ramp takes 250 ms; inside +-10 mm/s from 240 ms after the step on.
    assert fig["settling_time"] == pytest.approx(250.0, abs=10.0)


def test_step_figures_measure_overshoot_of_a_falling_step():
    t, v = ramp_trace(300, 50, 2500.0, overshoot=0.08)
    fig = step_figures(t, v, t_step=100.0, v0=300, v1=50, band=5.0)
    assert fig["slope"] == pytest.approx(2500.0, rel=0.02)
    assert fig["overshoot"] == pytest.approx(8.0, abs=0.5)
    assert fig["settling_time"] > 100.0


def test_a_speed_that_never_settles_has_no_settling_time():
    t = [float(x) for x in range(0, 500, 10)]
    v = [0.0 if x < 100 else 100.0 + (30.0 if (x // 10) % 2 else -30.0) for x in t]
    fig = step_figures(t, v, t_step=100.0, v0=0, v1=100, band=10.0)
    assert math.isnan(fig["settling_time"])


def test_crossing_time_interpolates_between_samples():
    assert crossing_time([0, 10], [0, 100], 25, True) == pytest.approx(2.5)
    assert math.isnan(crossing_time([0, 10], [0, 10], 25, True))


def test_limit_checks_both_bounds_and_refuses_nan():
    lim = Limit("x", "mm", low=-1.0, high=2.0)
    assert lim.check(0.0) and lim.check(2.0) and lim.check(-1.0)
    assert not lim.check(2.01) and not lim.check(-1.5) and not lim.check(math.nan)
    assert lim.describe() == "-1 .. 2 mm"
    assert Limit("y", "%", high=10).describe() == "<= 10 %"


def test_every_limit_file_loads_and_says_why(tmp_path):
    lim = Limits.load()
    assert {"step_response", "load_step"} <= set(lim)
    for topic in lim.values():
        for entry in topic.values():
            assert entry.why, f"{topic.topic}.{entry.name} has no reason"


def test_a_bad_limit_file_names_the_entry(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[speed]\nlow = 5\nhigh = 1\n")
    with pytest.raises(ValueError, match=r"\[speed\] low 5 > high 1"):
        load_limit_file(p)
    p.write_text("[speed]\nmax = 5\n")
    with pytest.raises(ValueError, match="unknown keys"):
        load_limit_file(p)


def test_missing_limit_names_the_file_and_what_it_has():
    with pytest.raises(KeyError, match="step_response.toml has no \\[nope\\]"):
        Limits.load()["step_response"]["nope"]


def test_record_passes_only_when_every_measurement_passes():
    ok = Measurement("a", 1.0, "mm", 0.0, 2.0, True)
    bad = Measurement("b", 5.0, "mm", 0.0, 2.0, False)
    assert Record("r", (ok,)).passed
    assert not Record("r", (ok, bad)).passed
    assert not Record("r", ()).passed


def test_report_table_lists_value_limits_and_verdict():
    rec = Record(
        "photo2",
        (Measurement("rise_slope", 987.6, "mm/s^2", 800.0, 1200.0, True),
         Measurement("overshoot", 12.0, "%", None, 10.0, False)),
        {"target": "sim"},
    )
    text = render_table(rec)
    assert text.splitlines()[0] == "photo2: FAIL"
    rows = [line.split("  ") for line in text.splitlines()]
    cells = [[c.strip() for c in r if c.strip()] for r in rows]
    assert ["rise_slope", "987.6 mm/s^2", "800 .. 1200 mm/s^2", "PASS"] in cells
    assert ["overshoot", "12 %", "<= 10 %", "FAIL"] in cells
    doc = json.loads(rec.to_json())
    assert doc["passed"] is False
    assert doc["measurements"][0]["value"] == 987.6


def test_every_shipped_scenario_parses():
    from hil.scenario import SCENARIOS_DIR

    names = sorted(p.stem for p in SCENARIOS_DIR.glob("*.toml"))
    assert "photo2_step" in names
    for name in names:
        sc = Scenario.load(name)
        assert sc.duration_ms > 0
        assert all(step["do"] in KEYWORDS for step in sc.steps)


def test_scenario_with_an_unknown_keyword_names_the_step(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[[step]]\ndo = "wait"\nms = 5\n[[step]]\ndo = "fly"\n')
    with pytest.raises(ScenarioError, match="step 2: unknown keyword 'fly'"):
        Scenario.load(p)


def test_scenario_step_missing_an_argument_says_which(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[[step]]\ndo = "set_speed"\nmc = 1\n')
    with pytest.raises(ScenarioError, match=r"step 1 \(set_speed\): missing speed"):
        Scenario.load(p)


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ScenarioError, match="known scenarios: .*photo2_step"):
        Scenario.load("no_such_scenario")
