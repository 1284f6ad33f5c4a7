"""Where the rig's fixture files are (fixtures/<kind>/NAME.toml), found by name or path.

One place knows the layout, so plants, scenarios, limits and benches are looked up alike and
an unknown name is answered with the names that exist. `load` also checks a file against its
typed schema (hil/schemas.py) before anything uses it.

The files are the repository's fixtures/ when the rig runs from a checkout, else the copy an
installed wheel carries (hil/_data/fixtures, read through importlib.resources; hil/locations.py).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from hil import locations


def root() -> Path:
    """The fixtures folder: the checkout's fixtures/, else the installed package's copy."""
    repo = locations.checkout()
    if repo is not None:
        return repo / "fixtures"
    return locations.packaged("fixtures")


FIXTURES = root()


class FixtureError(ValueError):
    """A fixture file that is not valid; the message names the file, the place and the fix."""


class FixtureNotFound(FixtureError, FileNotFoundError):
    """No fixture file of that name; the message lists the names that exist."""


def directory(kind: str) -> Path:
    """fixtures/<kind> (plants, scenarios, limits, benches, robots)."""
    return root() / kind


def known(kind: str) -> list[str]:
    """The names of the fixture files of one kind."""
    return sorted(p.stem for p in directory(kind).glob("*.toml"))


def find(kind: str, name_or_path: str | Path) -> tuple[Path, str | None]:
    """The file a name (fixtures/<kind>/NAME.toml) or a path means, and None; or the path it
    would be and a message naming what is known when it does not exist."""
    path = Path(name_or_path)
    if not path.suffix:
        path = directory(kind) / f"{name_or_path}.toml"
    if path.exists():
        return path, None
    names = ", ".join(known(kind)) or "none"
    what = {"benches": "bench", "limits": "limits topic"}.get(kind, kind[:-1])
    return path, f"no {what} {str(name_or_path)!r} ({path}); known {kind}: {names}"


def read(kind: str, name_or_path: str | Path, error: type[Exception]) -> tuple[Path, dict]:
    """The file a name or path means, parsed as TOML; `error` (the caller's exception class)
    names the file and what is wrong when it is missing or not TOML."""
    path, missing = find(kind, name_or_path)
    if missing:
        raise error(missing)
    try:
        return path, tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise error(f"{path}: {e}") from None


def load(kind: str, name_or_path: str | Path, schema: Any,
         error: type[Exception] = FixtureError,
         not_found: type[Exception] | None = None) -> tuple[Path, dict, Any]:
    """read() and check against schema (a hil/schemas.py type): the path, the raw TOML dict
    and the typed value; `error` says where the file is wrong and how to write it,
    `not_found` (default: error) that there is no such file."""
    from hil import schemas

    _, missing = find(kind, name_or_path)
    if missing:
        raise (not_found or error)(missing)
    path, raw = read(kind, name_or_path, error)
    return path, raw, schemas.check(path, raw, schema, error)
