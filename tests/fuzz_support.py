"""Shared helpers of the fuzzing tests: where the firmware node objects are, skip reasons."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil import sim

MUTANT = "dspid_mutant_skip_checksum"


def sim_exe(name: str = "dspid") -> Path:
    """A firmware's node object in the build the tests use ($HIL_BUILD, default build/host),
    or skip."""
    from hil.fuzz.drivers import firmware_name

    p = sim.executable(firmware_name(name))
    if not p.exists():
        hint = ("add `-include fuzz/rules.mk` to firmware/Makefile and run make -C firmware"
                if name == MUTANT else "run make -C firmware")
        pytest.skip(f"{p} is missing: {hint}")
    return p
