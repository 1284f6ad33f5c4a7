"""An output folder replaced as a whole: a run into a folder that holds an earlier run's files
writes into a hidden sibling first and swaps it in when it has finished. (A folder that holds
other files as well is written in place, its earlier report removed first.)

So a folder's `report.txt` always describes the files beside it: a run killed half-way (even by
SIGKILL) leaves the earlier run's folder exactly as it was, and its own files in
`.NAME.XXXX.partial` next to it. On Linux the swap is one `renameat2(RENAME_EXCHANGE)`, atomic;
where that is not available, two renames (a kill between them leaves both folders, the earlier
one as `.NAME.XXXX.old`, nothing lost).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from hil.file_modes import new_dir_mode

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


# What a run writes into its folder (hil/demo.py): a folder holding anything else is not only
# an earlier run's, and is never swapped away (`--out .` keeps the user's files).
RUN_SUFFIXES = frozenset({".txt", ".json", ".png", ".mcap", ".rrd"})
RUN_FOLDERS = frozenset({"reproducers"})
REPORTS = ("report.txt", "report.json")


def is_run_folder(out: Path) -> bool:
    """Everything in `out` is of the kinds a run writes."""
    return all((e.is_dir() and e.name in RUN_FOLDERS) or (e.is_file() and e.suffix in RUN_SUFFIXES)
               for e in out.iterdir())


def stage(out: Path) -> Path:
    """Where a run into `out` writes: `out` itself when it is new or empty (not created here:
    a run refused for bad input leaves nothing); a new
    hidden folder beside it (publish() swaps it in) when it holds an earlier run; `out` itself
    when it holds other files too or is where we are (a shell in it would be left in a deleted
    folder), after removing the earlier run's report (so no verdict stands beside files it
    does not describe)."""
    if not out.exists() or (out.is_dir() and not any(out.iterdir())):
        return out  # the run creates it once its input has been checked
    here = Path.cwd().resolve()
    if not is_run_folder(out) or out.resolve() in (here, *here.parents):
        for name in REPORTS:
            (out / name).unlink(missing_ok=True)
        return out
    return Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=out.parent))


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2); False where the system cannot."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError, TypeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint]
    rc = renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    return rc == 0


def publish(staged: Path, out: Path) -> None:
    """The finished run in `staged` becomes `out`; the earlier run's files go."""
    if staged == out:
        return
    staged.chmod(new_dir_mode())  # mkdtemp made it private; a folder as mkdir makes it
    if _exchange(staged, out):
        shutil.rmtree(staged)  # now the earlier run
        return
    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
    os.rename(out, old / "run")
    os.rename(staged, out)
    shutil.rmtree(old)


def moved(value: Any, staged: Path, out: Path) -> Any:
    """A path the run reported under `staged`, as it is once published under `out`."""
    if staged == out or not isinstance(value, (str, Path)):
        return value
    try:
        rel = Path(value).relative_to(staged)
    except ValueError:
        return value
    return type(value)(out / rel) if isinstance(value, str) else out / rel
