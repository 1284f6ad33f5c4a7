"""The timed vmcu's regression record (docs/vmcu.md "Speed"): whole timed bench logs — every
byte, pin change, PWM change, plant step, pose and reset, and each node's cycles, idle
cycles, ISR calls and preemptions — are the same as the recorded ones. Making the vmcu
faster must not move one preemption point; a change to the cost model records them anew
(`python -m tests.timed_trace_support --record`, with the reason in the commit)."""

from __future__ import annotations

import json

import pytest
from timed_trace_support import RECORD, SCENARIOS, digests


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_a_timed_bench_log_is_identical_to_the_recorded_one(name):
    recorded = json.loads(RECORD.read_text())[name]
    got = digests(name)
    differing = sorted(k for k in set(recorded) | set(got) if recorded.get(k) != got.get(k))
    assert not differing, (
        f"{name}: {', '.join(differing)} differ from {RECORD.name}; recorded "
        f"{ {k: recorded.get(k) for k in differing} }, now { {k: got.get(k) for k in differing} }"
        " (python -m tests.timed_trace_support --dump DIR writes the whole logs to diff)")


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_the_points_inline_fast_path_changes_nothing_but_speed(name, monkeypatch):
    """Every point through the slow path (as under arrival fuzzing) gives the same log."""
    monkeypatch.setenv("HIL_VMCU_SLOW_POINTS", "1")
    recorded = json.loads(RECORD.read_text())[name]
    assert digests(name) == recorded
