"""An installed rig finds its files without the repository: fixtures and simulator programs
through the package (importlib.resources), the lookup order of the programs, `hil --version`
from the package metadata, and the tools that need a checkout saying so. The wheel itself is
built, installed and run by scripts/wheel-check.sh (a CI step of its own)."""

from __future__ import annotations

import importlib.metadata
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

import hil
from hil import cli, fixtures, locations
from hil.engine import process
from hil.fuzz import seeds
from protocol import codegen

ROOT = Path(__file__).resolve().parent.parent
PACKAGE_DIR = Path(hil.__file__).resolve().parent


@pytest.fixture
def installed(monkeypatch: pytest.MonkeyPatch) -> None:
    """As if hil were an installed package: no checkout around it, no HIL_BUILD."""
    monkeypatch.setattr(locations, "checkout", lambda: None)
    monkeypatch.delenv("HIL_BUILD", raising=False)


@pytest.fixture
def packaged_copy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                  installed: None) -> Iterator[Path]:
    """A package laid out as the wheel lays out hil's data (_data/fixtures/<kind>/*.toml),
    importable, and standing in for hil as the package whose data is read."""
    pkg = tmp_path / "site" / "wheelhil"
    (pkg / "_data" / "fixtures" / "plants").mkdir(parents=True)
    (pkg / "__init__.py").write_text("", encoding="utf-8")
    (pkg / "_data" / "fixtures" / "plants" / "packaged.toml").write_text(
        'name = "packaged"\n', encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    monkeypatch.setattr(locations, "PACKAGE", "wheelhil")
    yield pkg
    sys.modules.pop("wheelhil", None)


def test_a_checkout_is_recognised_and_its_folders_are_used() -> None:
    assert locations.checkout() == ROOT
    assert fixtures.root() == ROOT / "fixtures"
    assert fixtures.directory("scenarios") == ROOT / "fixtures" / "scenarios"


def test_fixtures_come_from_the_package_through_importlib_resources(packaged_copy: Path) -> None:
    assert fixtures.root() == packaged_copy / "_data" / "fixtures"
    assert fixtures.known("plants") == ["packaged"]
    path, missing = fixtures.find("plants", "packaged")
    assert missing is None and path == packaged_copy / "_data" / "fixtures" / "plants" / \
        "packaged.toml"
    _, raw = fixtures.read("plants", "packaged", fixtures.FixtureError)
    assert raw == {"name": "packaged"}
    with pytest.raises(fixtures.FixtureError, match=r"no plant 'rino' \(.*wheelhil.*\); "
                                                    r"known plants: packaged"):
        fixtures.read("plants", "rino", fixtures.FixtureError)


def test_programs_come_from_hil_build_then_the_checkout_then_the_package(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv("HIL_BUILD", raising=False)
    assert process.build_dir() == ROOT / "build" / "host"
    monkeypatch.setenv("HIL_BUILD", "build/asan")  # relative: from the repository's root
    assert process.build_dir() == ROOT / "build" / "asan"
    monkeypatch.setenv("HIL_BUILD", str(tmp_path))
    assert process.build_dir() == tmp_path
    assert process.engine_program() == tmp_path / "engine"
    assert process.node_object("dspid") == tmp_path / "nodes" / "dspid.so"

    monkeypatch.setattr(locations, "checkout", lambda: None)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("HIL_BUILD", "mine")  # relative, no checkout: from the working folder
    assert process.build_dir() == tmp_path / "mine"
    monkeypatch.delenv("HIL_BUILD")
    assert process.build_dir() == PACKAGE_DIR / "_data" / "host"


def test_an_installed_package_without_programs_says_what_to_do(installed: None) -> None:
    with pytest.raises(process.SimError) as e:
        process.EngineProcess.spawn()
    text = str(e.value)
    assert str(PACKAGE_DIR / "_data" / "host" / "engine") in text
    assert "carries no such program" in text and "HIL_BUILD" in text


def test_version_is_the_package_metadata(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        cli.main(["--version"])
    assert e.value.code == 0
    want = importlib.metadata.version("dsnavcon-hil")
    assert capsys.readouterr().out == f"hil {want}\n"


def test_version_without_metadata_fails_with_the_fix(monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    def missing(name: str) -> str:
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", missing)
    with pytest.raises(SystemExit) as e:
        cli.main(["--version"])
    assert e.value.code == 1
    err = capsys.readouterr().err
    assert "no package metadata of dsnavcon-hil" in err and "pip install -e ." in err


def test_tools_that_write_the_repository_refuse_without_it(
        installed: None, monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(locations.NotACheckout, match=r"codegen works on the repository's files"):
        locations.require_checkout("codegen")
    assert seeds.main(["--check"]) == 2
    assert "run it from a checkout of the rig" in capsys.readouterr().err
    monkeypatch.setattr(codegen, "C_HEADER", tmp_path / "firmware" / "common" / "x.h")
    monkeypatch.setattr(codegen, "DOCS", tmp_path / "docs" / "protocol.md")
    assert codegen.main(["--check"]) == 2
    assert "not from an installed package" in capsys.readouterr().err
