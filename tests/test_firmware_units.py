"""The firmware's C unit tests (the pure modules of dsPID, dsODO and the protocol layers), run
from the build the rest of the suite uses ($HIL_BUILD, else build/host).

`make -C firmware test` runs them too; this file puts them in a pytest selection, so
`hil mutate` (which builds each mutant's unit-test programs beside its node objects,
docs/mutation.md) counts a mutant they catch as killed.
"""

from __future__ import annotations

import subprocess

import pytest

from hil.engine.process import build_dir

PROGRAMS = ("test_proto", "test_decode", "test_dspid", "test_dsodo")


@pytest.mark.parametrize("program", PROGRAMS)
def test_the_c_unit_tests_pass(program):
    path = build_dir() / program
    if not path.exists():
        pytest.skip(f"{path} is not built here (make -C firmware; hil mutate builds only "
                    "the mutated firmware's own)")
    r = subprocess.run([str(path)], capture_output=True, text=True, timeout=300)
    failed = [line for line in r.stderr.splitlines() if line.startswith("FAIL")]
    assert r.returncode == 0, f"{program} exited {r.returncode}:\n" + "\n".join(
        failed or (r.stdout + r.stderr).splitlines()[-30:])
    assert " passed, 0 failed" in r.stdout, r.stdout[-2000:]
