"""Every saved reproducer still shows its failure on the firmware it was found on, and the
real firmware passes it."""

from __future__ import annotations

from pathlib import Path

import pytest
from fuzz_support import sim_exe

from hil.fuzz.drivers import SimDriver
from hil.fuzz.fault import GenContext
from hil.fuzz.reproducer import REPRODUCERS, load, replay

FILES = sorted(Path(REPRODUCERS).glob("*.json"))


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_reproducer_fails_on_its_firmware_and_passes_on_dspid(path):
    rep = load(path)
    ctx = GenContext(rep.node_id, capabilities=SimDriver().capabilities)
    good = replay(lambda: SimDriver(rep.node_id, str(sim_exe())), ctx, rep.cases)
    assert good.verdict is not None and good.verdict.passed, good
    if rep.firmware not in ("dspid", "dspid_sim"):
        bad = replay(lambda: SimDriver(rep.node_id, str(sim_exe(rep.firmware))), ctx,
                     rep.cases)
        assert bad.matches(rep.kind, rep.check), bad
