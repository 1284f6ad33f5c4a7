"""The repository stands alone: no tracked file cites a design document a reader cannot open
(the facts such a document held belong in docs/, and comments cite docs/ instead)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
THIS = Path(__file__).resolve()
# Names of documents outside the repository that comments used to cite, and where they lay.
# "BRIEF" in capitals only: "brief" is an English word.
FORBIDDEN = re.compile(r"\bBRIEF\b|(?i:style\.md)|/work/shared")
NOT_TRACKED = {".git", ".venv", "build", "out", "node_modules", "__pycache__"}


def tracked_files() -> list[Path]:
    """The files git tracks; outside a git checkout, every file but build output."""
    if shutil.which("git") and (ROOT / ".git").exists():
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                             check=True, timeout=60).stdout
        return [ROOT / p for p in out.decode().split("\0") if p]
    found: list[Path] = []
    for folder, dirs, files in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in NOT_TRACKED]
        found.extend(Path(folder) / f for f in files)
    return found


def mentions(path: Path) -> list[str]:
    """`line: text` of every line of a text file naming such a document."""
    try:
        text = path.read_bytes()
    except (FileNotFoundError, IsADirectoryError):  # deleted in the work tree, a submodule
        return []
    if b"\0" in text[:8192]:
        return []  # binary
    return [f"{n}: {line.strip()}" for n, line in
            enumerate(text.decode("utf-8", "replace").splitlines(), 1) if FORBIDDEN.search(line)]


def test_no_tracked_file_cites_a_document_outside_the_repository() -> None:
    files = [p for p in tracked_files() if p.resolve() != THIS]
    assert len(files) > 100  # the listing worked
    found = {str(p.relative_to(ROOT)): m for p in files if (m := mentions(p))}
    assert not found, (
        "cite docs/ (put the fact there) instead of a document the repository does not hold: "
        f"{found}")


def test_the_check_finds_such_a_citation(tmp_path: Path) -> None:
    sample = tmp_path / "speed.h"
    sample.write_text("#define X 1  /* the Rino wheel (" + "BRIEF" + " 5) */\n"
                      "/* in brief: fine */\n# see " + "STYLE" + ".md\n")
    assert mentions(sample) == [f"1: #define X 1  /* the Rino wheel ({'BRIEF'} 5) */",
                                f"3: # see {'STYLE'}.md"]
