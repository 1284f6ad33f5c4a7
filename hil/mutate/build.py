"""Building mutants: a built copy of the unmutated firmware, and each mutant derived from it.

The snapshot is firmware/ copied to WORK/pristine/firmware and its node objects built there
(make -C WORK/pristine/firmware BUILD=WORK/pristine/build nodes/dspid.so ...). A mutant is the
snapshot copied to its own folder, file times kept, its edits written (so the edited files are
newer than their objects), the dependency files pointed at the new build folder, and make
run again: only the objects that depend on an edited file are compiled again. Beside the
rebuilt node objects the build folder links the reference build's engine and its other
nodes, so HIL_BUILD=<mutant>/build runs the mutant where a test asks for that firmware and
the unmutated build for everything else. A zero-time build of a mutated node is not made (nor
linked): a zero-time run then loads the mutant's timed build, as hil.engine.process does
where there is no zero-time one.
"""

from __future__ import annotations

import shutil
import subprocess
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from hil.mutate.sites import Mutant

BUILD_TIMEOUT_S = 900.0  # one make of the snapshot or a mutant; longer is a hung compiler
LOG_LINES = 12  # of a failed build's output kept in the report


class BuildError(RuntimeError):
    """The unmutated firmware does not build in its copy; the message has make's output."""


@dataclass(frozen=True)
class Snapshot:
    """The unmutated firmware, built, to derive mutants from."""

    root: Path  # holds firmware/ and build/
    nodes: tuple[str, ...]  # the node objects built (the others are links)
    reference: Path  # the build folder the engine and the other nodes come from
    san: bool
    unit_tests: tuple[str, ...] = ()  # the C unit-test programs built with them

    @property
    def firmware(self) -> Path:
        return self.root / "firmware"

    @property
    def build(self) -> Path:
        return self.root / "build"


@dataclass(frozen=True)
class BuildResult:
    """One mutant's build."""

    ok: bool
    build: Path  # the folder to run it from (HIL_BUILD)
    seconds: float
    log: str  # the compiler's complaint when it failed, else ""
    rebuilt: bool  # a node object was made again (False: the edit is in no object)


def _make(firmware: Path, build: Path, nodes: Sequence[str], san: bool, jobs: int,
          timeout_s: float, question: bool = False,
          unit_tests: Sequence[str] = ()) -> subprocess.CompletedProcess[str]:
    """make the nodes and unit tests (question: only ask whether they are up to date, status
    0 if so)."""
    cmd = ["make", "-s", "-C", str(firmware), f"BUILD={build}", f"ROOT={firmware.parent}",
           f"-j{jobs}", *(["-q"] if question else []),
           *(str(build / "nodes" / f"{n}.so") for n in nodes),
           *(str(build / t) for t in unit_tests)]
    if san:
        cmd.insert(2, "SAN=1")  # before -C DIR
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=timeout_s, check=False)


def _complaint(output: str) -> str:
    """The lines of a build's output that say what failed (errors first)."""
    lines = [x for x in output.splitlines() if x.strip()]
    errors = [x for x in lines if "error" in x.lower()]
    return "\n".join((errors or lines)[:LOG_LINES])


def _link_reference(build: Path, reference: Path, built: Sequence[str]) -> None:
    """Link the reference build's engine and the nodes not built here into `build`."""
    engine = reference / "engine"
    if not engine.exists():
        raise BuildError(f"{engine}: no engine in the reference build; run "
                         "`make -C firmware` (or point HIL_BUILD at a built folder)")
    (build / "engine").symlink_to(engine)
    for sub in ("nodes", "nodes/zero"):
        src = reference / sub
        if not src.is_dir():
            continue
        (build / sub).mkdir(parents=True, exist_ok=True)
        for so in sorted(src.glob("*.so")):
            if so.stem not in built and not (build / sub / so.name).exists():
                (build / sub / so.name).symlink_to(so.resolve())


def create_snapshot(where: Path, nodes: Sequence[str], source: Path, reference: Path,
                    san: bool = False, jobs: int = 1,
                    timeout_s: float = BUILD_TIMEOUT_S,
                    unit_tests: Sequence[str] = ()) -> Snapshot:
    """Copy `source` (a firmware/ folder) to where/firmware and build the nodes (and the unit
    tests) there."""
    where.mkdir(parents=True, exist_ok=True)
    shutil.copytree(source, where / "firmware", symlinks=True,
                    ignore=shutil.ignore_patterns("__pycache__"))
    snap = Snapshot(where, tuple(nodes), reference, san, tuple(unit_tests))
    try:
        proc = _make(snap.firmware, snap.build, nodes, san, jobs, timeout_s,
                     unit_tests=unit_tests)
    except subprocess.TimeoutExpired:
        raise BuildError(f"the unmutated firmware took over {timeout_s:.0f} s to build in "
                         f"{snap.firmware}") from None
    if proc.returncode == 0 and _make(snap.firmware, snap.build, nodes, san, jobs, timeout_s,
                                      question=True, unit_tests=unit_tests).returncode != 0:
        # A file made on the way may be remade by the next make (the configuration words'
        # source, deleted as an intermediate the first time): make once more, so that a
        # mutant's make does only what its edit asks for.
        proc = _make(snap.firmware, snap.build, nodes, san, jobs, timeout_s,
                     unit_tests=unit_tests)
    if proc.returncode != 0:
        raise BuildError(f"the unmutated firmware does not build in {snap.firmware} "
                         f"(make exited {proc.returncode}); fix the build first "
                         f"(`make -C firmware`):\n{_complaint(proc.stdout)}")
    _link_reference(snap.build, reference, nodes)
    return snap


def _retarget_dependencies(build: Path, old: Path) -> None:
    """Point the make dependency files copied from `old` at `build` (they name their
    objects by absolute path)."""
    before, after = str(old), str(build)
    for d in build.rglob("*.d"):
        text = d.read_text(encoding="utf-8")
        if before in text:
            d.write_text(text.replace(before, after), encoding="utf-8")


def build_mutant(mutant: Mutant, where: Path, snapshot: Snapshot,
                 timeout_s: float = BUILD_TIMEOUT_S) -> BuildResult:
    """Build `mutant` in the new folder `where` from the snapshot."""
    t0 = time.monotonic()
    shutil.copytree(snapshot.root, where, symlinks=True)
    build = where / "build"
    _retarget_dependencies(build, snapshot.build)
    for f, (_, new) in mutant.mutated(snapshot.firmware).items():
        path = where / "firmware" / f
        path.write_text(new, encoding="utf-8")  # now: newer than the snapshot's objects
    nodes = [build / "nodes" / f"{n}.so" for n in snapshot.nodes]
    nodes += [build / t for t in snapshot.unit_tests]
    before = [p.stat().st_mtime_ns for p in nodes]
    try:
        proc = _make(where / "firmware", build, snapshot.nodes, snapshot.san, 1, timeout_s,
                     unit_tests=snapshot.unit_tests)
    except subprocess.TimeoutExpired:
        return BuildResult(False, build, time.monotonic() - t0,
                           f"make took over {timeout_s:.0f} s", False)
    seconds = time.monotonic() - t0
    if proc.returncode != 0:
        return BuildResult(False, build, seconds, _complaint(proc.stdout), False)
    rebuilt = any(p.stat().st_mtime_ns != b for p, b in zip(nodes, before, strict=True))
    return BuildResult(True, build, seconds, "", rebuilt)
