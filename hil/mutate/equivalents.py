"""Equivalent mutants: the ones no test can kill because they behave as the firmware does,
each listed by id with a written reason (fixtures/mutants/equivalent.toml, docs/mutation.md).

    [[mutant]]
    id = "dspid-timebase.c-off-by-one-0123abcd"
    site = "dspid/timebase.c:44:35"        # where it was when judged (for the reader)
    reason = "heartbeat_ms saturates at 0xFF: < 0x100 and < 0xFF differ only ..."

They are left out of the score and shown as equivalent in the report, not built or run.
"""

from __future__ import annotations

from pathlib import Path

from hil import fixtures, schemas
from hil.mutate.sites import MutateError

KIND = "mutants"  # fixtures/mutants/
DEFAULT = "equivalent"  # fixtures/mutants/equivalent.toml


def default_path() -> Path:
    return fixtures.directory(KIND) / f"{DEFAULT}.toml"


def load(path: Path) -> dict[str, str]:
    """id -> reason of every mutant the file lists; MutateError naming the file and the fix
    when it is missing, not TOML, off the schema or lists an id twice."""
    if not path.is_file():
        raise MutateError(f"--equivalents {path}: no such file; give a TOML file of "
                          "[[mutant]] tables (id, reason), as fixtures/mutants/equivalent.toml")
    _, _, typed = fixtures.load(KIND, path, schemas.EquivalentFile, MutateError)
    out: dict[str, str] = {}
    for entry in typed.mutant:
        if entry.id in out:
            raise MutateError(f"{path}: mutant {entry.id!r} is listed twice; keep one entry")
        out[entry.id] = entry.reason
    return out
