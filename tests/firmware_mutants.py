"""Mutants of the dsPID firmware for the tests that must catch them (no tests here).

Each is built by the mutation tool's library (hil/mutate, docs/mutation.md): a snapshot of
the firmware built once in a temporary folder, each mutant copied from it with its change and
rebuilt there, beside links to the real engine, so `HIL_BUILD=<folder>` runs it. The critical
sections are the remove-critical-section operator's mutants of the named functions; the
priority mutant is written by hand (6 -> 1, far below the heartbeat, where the operator goes
one level). Either must be found exactly once: a mutant that silently stopped applying would
pass every test.
"""

from __future__ import annotations

import os
from pathlib import Path

from hil.engine.process import build_dir
from hil.mutate import build, sites

REPO = Path(__file__).resolve().parents[1]
FIRMWARE = REPO / "firmware"

# The capture ISR below the heartbeat's priority: the heartbeat preempts it in the middle of
# the speed window it hands over (board.h says why they share a level).
_TEXT = {"capture_priority_1": [("dspid/board.h", "#define IPL_CAPTURE 6",
                                 "#define IPL_CAPTURE 1")]}
# name -> the function whose masking of INT0 the mutant drops:
#   int0_unmasked_take   the main loop's read-and-zero of the odometry accumulator
#   kvel_unmasked_write  the 32-bit speed constant written by the main loop (an `L` command)
#                        while the heartbeat ISR reads it: two 16-bit stores on the chip
_UNMASKED = {"int0_unmasked_take": "heartbeat_take_counts",
             "kvel_unmasked_write": "heartbeat_set_kvel"}
MUTANTS = (*_TEXT, *_UNMASKED)


def mutant(name: str) -> sites.Mutant:
    """The mutant called `name`."""
    if name in _TEXT:
        return sites.from_text(name, "dspid", _TEXT[name], FIRMWARE)
    found = sites.enumerate_mutants("dspid", FIRMWARE, ["remove-critical-section"])
    return sites.only(found, "remove-critical-section", function=_UNMASKED[name])


def snapshot(where: Path) -> build.Snapshot:
    """The unmutated dsPID built in `where`, to build mutants from."""
    reference = build_dir()
    return build.create_snapshot(where, ("dspid",), FIRMWARE, reference,
                                 san=reference.name == "asan", jobs=os.cpu_count() or 1)


def build_mutant(name: str, where: Path, snap: build.Snapshot | None = None) -> Path:
    """Build mutant `name` under `where` (from `snap`, else a snapshot made there); the folder
    to use as HIL_BUILD."""
    snap = snap or snapshot(where / "pristine")
    result = build.build_mutant(mutant(name), where / "mutant", snap)
    if not (result.ok and result.rebuilt):
        raise AssertionError(f"mutant {name} did not build into a new dspid.so:\n{result.log}")
    return result.build
