"""The wheel's build step (docs/packaging.md); the package's metadata is in pyproject.toml.

A wheel of the rig carries what an installed `hil` needs besides its Python code, in
hil/_data/ (hil/locations.py reads it):

* fixtures/: every fixtures/<kind>/*.toml of the repository (scenarios, limits, plants,
  benches, robots, ...), copied as they are;
* host/: the simulator programs, the bench engine and the firmwares' node objects
  (nodes/*.so), from the firmware's host build, `make -C firmware all` into build/host, the
  folder scripts/bootstrap.sh builds too (make rebuilds what is stale, nothing else).

The programs are native code, so the wheel is tagged for this platform (py3-none-<platform>),
not py3-none-any. An editable install (`pip install -e .`) runs from the checkout and skips
both copies: the rig then reads fixtures/ and build/host themselves.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from setuptools import Distribution, setup
from setuptools.command.bdist_wheel import bdist_wheel
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
FIRMWARE = ROOT / "firmware"
FIXTURES = ROOT / "fixtures"
HOST_BUILD = ROOT / "build" / "host"
DATA = Path("hil") / "_data"  # in the package; hil/locations.py (DATA) reads it


class BuildError(RuntimeError):
    """The wheel cannot be built as asked; the message says what is missing and the fix."""


def copy_fixtures(src: Path, dest: Path) -> list[Path]:
    """Every <kind>/*.toml under src into dest/<kind>/; the files written."""
    written = []
    for kind in sorted(p for p in src.iterdir() if p.is_dir()):
        for f in sorted(kind.glob("*.toml")):
            (dest / kind.name).mkdir(parents=True, exist_ok=True)
            written.append(Path(shutil.copy2(f, dest / kind.name / f.name)))
    if not written:
        raise BuildError(f"no fixture files under {src}: build the wheel from a checkout")
    return written


def _make(*args: str) -> str:
    """Run make on the firmware's Makefile (host build, no sanitizers, into HOST_BUILD)."""
    cmd = ["make", "-C", str(FIRMWARE), "SAN=0", f"BUILD={HOST_BUILD}", *args]
    # The build's own tools (vmcu/tools/gen_config.py) run on the system's python3, which
    # must not see the isolated build environment's path settings (pip's sitecustomize).
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONNOUSERSITE",
                                                             "PYTHONHOME")}
    try:
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, text=True, check=False, env=env)
    except FileNotFoundError:
        raise BuildError("building the wheel compiles the simulator (make -C firmware): "
                         "install make and gcc") from None
    if proc.returncode != 0:
        raise BuildError(f"{' '.join(cmd)} failed with exit status {proc.returncode} (its "
                         "errors are above); the wheel carries the simulator, so it needs a "
                         "host build that compiles")
    return proc.stdout


def build_programs(dest: Path) -> list[Path]:
    """Build the firmware for the host and copy the engine and the node objects (the programs
    `make -C firmware all` builds, as its list-programs names them) into dest."""
    if not (FIRMWARE / "Makefile").is_file():
        raise BuildError(f"{FIRMWARE}/Makefile is missing: build the wheel from a checkout")
    _make("-s", "all", f"-j{os.cpu_count() or 1}")
    written = []
    for line in _make("-s", "list-programs").split():
        program = Path(line)
        rel = program.relative_to(HOST_BUILD)
        if not (rel == Path("engine") or rel.parent in (Path("nodes"), Path("nodes/zero"))):
            continue  # C tools of the repository (proto_decode, benchmarks): not the rig's
        (dest / rel).parent.mkdir(parents=True, exist_ok=True)
        written.append(Path(shutil.copy2(program, dest / rel)))
    if not any(p.name == "engine" for p in written):
        raise BuildError("make -C firmware list-programs names no engine")
    return written


class BuildPyWithSimulator(build_py):
    """build_py, plus the fixture files and the simulator programs into hil/_data/."""

    def run(self) -> None:
        super().run()
        if self.editable_mode:
            return  # runs from the checkout: fixtures/ and build/host are read there
        out = Path(self.build_lib) / DATA
        shutil.rmtree(out, ignore_errors=True)  # nothing stale from an earlier build
        copy_fixtures(FIXTURES, out / "fixtures")
        build_programs(out / "host")


class WithPrograms(Distribution):
    """A distribution with native code (the programs), installed as platform files: the
    wheel's root is platlib, not purelib."""

    def has_ext_modules(self) -> bool:
        return True


class PlatformWheel(bdist_wheel):
    """A wheel for this platform (native programs inside), for any Python 3: the programs are
    run, not imported, so no Python ABI is tied to them."""

    def get_tag(self) -> tuple[str, str, str]:
        _, _, platform = super().get_tag()
        return "py3", "none", platform


setup(distclass=WithPrograms,
      cmdclass={"build_py": BuildPyWithSimulator, "bdist_wheel": PlatformWheel})
