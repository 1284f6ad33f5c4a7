"""$HIL_ARRIVAL: interrupt-arrival fuzzing for every timed node of every bench (docs/vmcu.md
"The timed mode"), the switch scripts/test.sh runs the integration tests under over seeds."""

from __future__ import annotations

import pytest

from hil.engine.bench import Bench, BenchError, NodeSpec, arrival_from_env, with_arrival
from hil.engine.session import BenchSession

MS = 1_000_000


def test_unset_or_empty_means_no_fuzzing(monkeypatch):
    monkeypatch.delenv("HIL_ARRIVAL", raising=False)
    assert arrival_from_env() is None
    monkeypatch.setenv("HIL_ARRIVAL", "  ")
    assert arrival_from_env() is None


def test_the_costs_and_the_seed_are_read(monkeypatch):
    monkeypatch.setenv("HIL_ARRIVAL", "jitter=3, stretch=400, seed=7")
    assert arrival_from_env() == ({"jitter": 3, "stretch": 400}, 7)
    monkeypatch.setenv("HIL_ARRIVAL", "stretch=100")
    assert arrival_from_env() == ({"stretch": 100}, 1)


@pytest.mark.parametrize("bad", ["jitter", "jitter=x", "speed=3", "jitter=3;seed=1",
                                 "seed=4", "jitter=70000"])
def test_a_bad_setting_is_refused_with_the_expected_form(monkeypatch, bad):
    monkeypatch.setenv("HIL_ARRIVAL", bad)
    with pytest.raises(BenchError, match="HIL_ARRIVAL"):
        arrival_from_env()


def test_only_timed_nodes_without_their_own_fuzzing_get_it():
    arrival = ({"jitter": 3, "stretch": 100}, 5)
    timed = NodeSpec("mc1", timing="timed", costs={"block": 4})
    assert with_arrival(timed, 2, arrival) == NodeSpec(
        "mc1", timing="timed", costs={"block": 4, "jitter": 3, "stretch": 100}, timing_seed=7)
    zero = NodeSpec("mc1", timing="zero")
    assert with_arrival(zero, 0, arrival) == zero
    own = NodeSpec("mc1", timing="timed", costs={"jitter": 1}, timing_seed=9)
    assert with_arrival(own, 0, arrival) == own
    assert with_arrival(timed, 0, None) == timed


def _idle_cycles() -> int:
    bench = Bench.single("dspid", presets={"cs": 1, "txen": 1}, timing="timed")
    s = BenchSession.start(bench)
    try:
        mcu = s.nodes[0]
        mcu.heartbeat_every(MS)
        mcu.encoder_segment(2000, 40 * MS)
        s.run_until(40 * MS, keep=False)
        return mcu.stats()["idle_cycles"]
    finally:
        s.close()


def test_a_seed_is_one_interleaving_reproduced_and_another_seed_is_another(monkeypatch):
    monkeypatch.delenv("HIL_ARRIVAL", raising=False)
    plain = _idle_cycles()
    monkeypatch.setenv("HIL_ARRIVAL", "jitter=3,stretch=100,seed=1")
    one = _idle_cycles()
    assert _idle_cycles() == one, "the same seed, the same run"
    monkeypatch.setenv("HIL_ARRIVAL", "jitter=3,stretch=100,seed=2")
    two = _idle_cycles()
    assert len({plain, one, two}) == 3, "fuzzing changes where the code's time goes"
    assert one < plain and two < plain, "the extra cycles are busy time"
