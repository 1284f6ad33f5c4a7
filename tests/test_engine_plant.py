"""The engine's plant (firmware/engine/plant.c) against the Python reference (hil/plant.py,
hil/emulators/plant_feed.py): the shared scenarios run closed-loop on the engine, and the
inputs of every 1 ms step (duty, H-bridge, load resistor) are replayed through the Python
model. Both evaluate the same IEEE-754 double expressions in the same order with the same
libm functions, so the trajectories must agree bit for bit, every ms."""

from __future__ import annotations

import math

import pytest

from hil.emulators.plant_feed import PlantFeed
from hil.scenario import Scenario, run_scenario
from hil.targets import make_target
from hil.targets.rig import Rig

pytestmark = pytest.mark.needs("bench", "plant")

FIELDS = ("w", "position_counts", "current_a", "mean_current_a", "voltage_v")


def _engine_steps(name: str):
    sc = Scenario.load(name)
    rig = Rig(make_target("sim", mcs=sc.mcs), plant=sc.plant, trace=True)
    try:
        rig.start(assign_ids="12"[: sc.mcs])
        run_scenario(sc, rig)
    finally:
        rig.close()
    return sc, rig.plant_steps


@pytest.mark.parametrize("name", ["photo2_step", "load_step"])
def test_engine_plant_is_bit_exact_with_the_python_model_every_ms(name):
    sc, steps = _engine_steps(name)
    nodes = sorted({s.node for s in steps})
    assert len(nodes) == sc.mcs
    for node in nodes:
        mine = [s for s in steps if s.node == node]
        assert len(mine) > 2000  # the whole scenario, one step per ms
        feed = PlantFeed.from_params(sc.plant)
        loads = set()
        for s in mine:
            k = s.t_ns // 1_000_000
            load = s.load_ohm if s.has_load else None
            loads.add(load)
            feed.plant.set_load_resistance(load)
            feed.duty, feed.hbridge = s.duty, bool(s.hbridge)
            seg, volts = feed.window(k)
            st = feed.plant.state
            got = {f: getattr(s, f) for f in FIELDS}
            want = {f: getattr(st, f) for f in FIELDS}
            assert got == want, f"{name} mc{node + 1} window {k}: {got} != {want}"
            assert (s.counts, s.volts) == (seg.counts, volts), (name, node, k)
            assert (s.counts_in, s.counts_out) == (feed.encoder.counts_in,
                                                   feed.encoder.counts_out)
        # the run exercised the model: the motor turned, and the load step happened
        assert max(abs(s.w) for s in mine) > 100
        if name == "load_step":
            assert {4.0} <= loads


def test_a_model_one_ulp_off_is_caught_by_the_comparison():
    # The check above is exact: the Python model with its inertia one ulp off already differs
    # from the engine's trajectory, though by less than 1e-9 relative.
    sc, steps = _engine_steps("load_step")
    feed = PlantFeed.from_params(sc.plant)
    feed.plant.params.inertia = math.nextafter(feed.plant.params.inertia, math.inf)
    differ = 0
    for s in (x for x in steps if x.node == 0):
        feed.plant.set_load_resistance(s.load_ohm if s.has_load else None)
        feed.duty, feed.hbridge = s.duty, bool(s.hbridge)
        feed.window(s.t_ns // 1_000_000)
        if feed.plant.state.w != s.w:
            differ += 1
            assert math.isclose(feed.plant.state.w, s.w, rel_tol=1e-9, abs_tol=1e-12)
    assert differ > 100
