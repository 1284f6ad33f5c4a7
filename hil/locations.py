"""Where the rig's files are: the repository it runs from, or the copies an installed wheel
carries (docs/packaging.md).

Run from a checkout (scripts/bootstrap.sh's editable install, or the source folder on the
path), the rig reads the repository: fixtures/ and the host build in build/host. Installed
from a wheel there is no repository; the wheel's build step put the fixture files and the
simulator programs into the package, under hil/_data/, read through importlib.resources:

    hil/_data/fixtures/<kind>/NAME.toml     the repository's fixtures/<kind>/*.toml
    hil/_data/host/engine                   the bench engine (make -C firmware)
    hil/_data/host/nodes/NAME.so            the firmwares on the virtual dsPIC30F

Tools that change the repository's files (protocol.codegen, hil.fuzz.seeds) need the
checkout and say so (`require_checkout`).
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

# The package whose data folder holds the packaged copies, and that folder's name in it.
PACKAGE = "hil"
DATA = "_data"
# What marks the repository: files an installed package never sits next to.
CHECKOUT_MARKERS = ("pyproject.toml", "firmware/Makefile", "fixtures")


class NotACheckout(RuntimeError):
    """A tool that needs the repository's files ran from an installed package."""


def checkout() -> Path | None:
    """The repository this hil runs from, or None when it is an installed package."""
    root = Path(__file__).resolve().parents[1]
    if all((root / marker).exists() for marker in CHECKOUT_MARKERS):
        return root
    return None


def packaged(*parts: str) -> Path:
    """A file or folder the wheel packaged (hil/_data/PARTS...), as a filesystem path (it may
    not exist: a checkout has no packaged copies)."""
    res = importlib.resources.files(PACKAGE).joinpath(DATA, *parts)
    if not isinstance(res, Path):
        raise RuntimeError(
            f"{PACKAGE} is imported from an archive ({res}); the simulator programs and "
            "fixture files must be real files: install the wheel with pip into a folder"
        )
    return res


def require_checkout(what: str) -> Path:
    """The repository's root; NotACheckout naming `what` and the fix when there is none."""
    root = checkout()
    if root is None:
        raise NotACheckout(
            f"{what} works on the repository's files (firmware/, docs/, fixtures/), and this "
            f"hil is an installed package ({Path(__file__).resolve().parent}): run it from a "
            "checkout of the rig (scripts/bootstrap.sh there sets it up)"
        )
    return root
