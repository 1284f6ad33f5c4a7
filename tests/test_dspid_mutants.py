"""The timed vmcu makes dsPID's tests sensitive to its interrupt priorities and critical
sections: mutants that change one of them fail, the real firmware passes, and the zero-time
mode (where interrupts never preempt code) is shown to be blind to both (docs/vmcu.md
"Time", docs/fuzzing.md "Interrupt-arrival fuzzing")."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path

import pytest
from firmware_mutants import build_mutant, snapshot

from hil.engine.torn import TornAccess
from hil.fuzz import arrival
from hil.sim import SimMcu
from hil.sim.link import Costs
from protocol import Packet

REPRODUCER = Path(__file__).resolve().parents[1] / "fixtures" / "fuzz" / "arrival" / \
    "int0_unmasked_take.json"


@pytest.fixture(scope="module")
def mutants(tmp_path_factory):
    """name -> HIL_BUILD folder of each mutant (one snapshot build, then a few s each)."""
    snap = snapshot(tmp_path_factory.mktemp("pristine"))
    return {name: build_mutant(name, tmp_path_factory.mktemp(name), snap)
            for name in ("capture_priority_1", "int0_unmasked_take", "kvel_unmasked_write")}


def _outliers(samples: list[int]) -> int:
    typical, _ = Counter(samples).most_common(1)[0]
    return sum(1 for s in samples if abs(s - typical) > 2)


def test_dspid_measures_a_steady_speed_without_outliers_in_the_timed_mode():
    samples = arrival.speed_samples()
    assert len(samples) > 500 and _outliers(samples) == 0


def test_a_capture_isr_below_the_heartbeat_tears_the_speed_window(mutants, monkeypatch):
    monkeypatch.setenv("HIL_BUILD", str(mutants["capture_priority_1"]))
    # the real firmware has none (above) in every interleaving; the mutant 72 in the default
    # one, 8-10 where HIL_ARRIVAL's jitter moves the heartbeats (seeds 1-3 of scripts/test.sh)
    outliers = _outliers(arrival.speed_samples())
    print(f"{outliers} torn speed windows")
    assert outliers >= 3
    # the zero-time mode cannot see it: nothing preempts the capture ISR there
    assert _outliers(arrival.speed_samples(timing="zero")) == 0


def test_dspid_keeps_every_count_while_heartbeats_land_across_its_poll_handling():
    result = arrival.run_counts(arrival.ArrivalCase(seed=3, trials=3000))
    assert result.passed, result
    assert result.window_ns > 10_000  # the sweep covered the whole handling of a poll


def test_an_unmasked_take_is_found_by_arrival_fuzzing_and_minimised(mutants, monkeypatch,
                                                                    tmp_path):
    monkeypatch.setenv("HIL_BUILD", str(mutants["int0_unmasked_take"]))
    case = arrival.ArrivalCase(seed=1, trials=1500)
    found = arrival.run_counts(case)
    assert not found.passed and found.lost > 0
    small = arrival.minimise(case)
    assert small.trials < case.trials
    replayed = arrival.run_counts(small)
    assert replayed.lost > 0  # the reproducer reproduces, the same on every run
    assert arrival.run_counts(small) == replayed
    path = arrival.save(replayed, tmp_path / "r.json")
    assert arrival.load(path) == small
    # another seed of the stretch finds it too
    assert not arrival.run_counts(replace(case, seed=2)).passed


def test_the_saved_reproducer_passes_on_dspid():
    case = arrival.load(REPRODUCER)
    assert arrival.run_counts(case).passed


def _kvel_while_the_heartbeat_reads_it(writes: int, stretch: int = 2000, seed: int = 5) -> None:
    """`L` commands, the 32-bit speed constant changing in both halves each time, while the
    1 ms heartbeat reads it (the wheel turns: the speed is computed from it every ms);
    arrival fuzzing widens the window between a store's halves."""
    with SimMcu.start("dspid", "--timing", "timed", "--pin", "cs=1", "--pin", "txen=1") as m:
        m.set_timing(True, Costs(stretch=stretch), seed)
        m.heartbeat_every(1_000_000)
        m.encoder_segment(60 * (30 + writes * 3), (30 + writes * 3) * 1_000_000)
        m.run_for(20_000_000)
        assert m.read_var("kvel") != 0x0001_2345
        for k in range(writes):
            kvel = 0x0001_2345 if k % 2 else 0x0002_6789
            m.uart_send(Packet("9", "L", kvel.to_bytes(4, "big")).encode())
            m.run_for(2_700_000)  # 7 bytes at 57600 baud, and the main loop's turn
        m.run_for(5_000_000)
        assert m.read_var("kvel") == kvel  # the commands were taken


def test_dspid_writes_its_speed_constant_whole_while_the_heartbeat_reads_it():
    _kvel_while_the_heartbeat_reads_it(400)  # no TornAccess


def test_a_speed_constant_written_without_masking_is_a_torn_access(mutants, monkeypatch):
    monkeypatch.setenv("HIL_BUILD", str(mutants["kvel_unmasked_write"]))
    with pytest.raises(TornAccess) as e:
        _kvel_while_the_heartbeat_reads_it(400)
    text = str(e.value)
    assert "half-written 32-bit value" in text and "heartbeat_set_kvel" in text
    assert "speed_meter_update" in text  # the ISR's site, named
