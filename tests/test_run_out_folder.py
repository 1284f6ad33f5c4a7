"""`hil run` / `hil demo` into a folder that holds an earlier run (hil/staging.py): the folder
is replaced as a whole when the new run has finished, and a run killed half-way leaves it as
it was, so a report never stands beside files it does not describe."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hil import staging
from hil.engine.process import engine_program, node_object

ROOT = Path(__file__).resolve().parents[1]

needs_sim = pytest.mark.skipif(
    not (node_object("dspid").exists() and engine_program().exists()),
    reason="dspid or the engine is not built (make -C firmware)",
)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def hil_run(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "hil.cli", "run", "photo2_step", "--out",
                             str(out), "--no-progress", *extra], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@needs_sim
def test_a_run_killed_in_a_folder_of_an_earlier_run_leaves_that_run_whole(tmp_path):
    out = tmp_path / "d1"
    first = hil_run(out)
    assert first.wait(120) == 0, first.stderr.read()
    before = snapshot(out)
    assert {"report.txt", "run.mcap", "photo2_step.png"} <= set(before)

    second = hil_run(out)
    deadline = time.monotonic() + 60
    partial: list[Path] = []
    while not partial and time.monotonic() < deadline:  # until it is writing its capture
        partial = [p for p in tmp_path.glob(".d1.*.partial") if (p / "run.mcap").exists()]
        time.sleep(0.01)
    assert partial, "the second run never started writing"
    second.send_signal(signal.SIGKILL)
    second.wait(20)
    assert snapshot(out) == before, "the earlier run's folder changed"
    assert not (partial[0] / "report.txt").exists()

    # a run that finishes replaces the folder whole: nothing of the earlier run is left
    (out / "stale.png").write_bytes(b"from an earlier version")
    third = hil_run(out, "--json")
    assert third.wait(120) == 0, third.stderr.read()
    after = snapshot(out)
    assert "stale.png" not in after and "report.json" in after
    assert [p for p in tmp_path.iterdir() if p.name.startswith(".d1.") and
            p.name.endswith(".old")] == []
    assert str(tmp_path / "d1" / "run.mcap") in third.stdout.read()  # paths as published
    assert oct(out.stat().st_mode & 0o777) == oct(0o777 & ~_umask())


def _umask() -> int:
    mask = os.umask(0o22)
    os.umask(mask)
    return mask


def test_a_folder_with_other_files_is_written_in_place_without_its_old_report(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.md").write_text("the user's notes\n")
    (out / "report.txt").write_text("PASS (an earlier run)\n")
    assert staging.stage(out) == out
    assert not (out / "report.txt").exists() and (out / "notes.md").exists()


def test_the_working_folder_is_never_swapped_away(tmp_path, monkeypatch):
    out = tmp_path / "here"
    out.mkdir()
    (out / "report.txt").write_text("PASS\n")
    monkeypatch.chdir(out)
    assert staging.stage(Path(".")) == Path(".")
    assert staging.stage(out) == out


def test_stage_and_publish_swap_a_run_folder(tmp_path):
    out = tmp_path / "run"
    assert staging.stage(out) == out and not out.exists()  # new: written in place, by the run
    out.mkdir()
    (out / "report.txt").write_text("old\n")
    (out / "reproducers").mkdir()
    staged = staging.stage(out)
    assert staged != out and staged.parent == tmp_path and staged.name.startswith(".run.")
    (staged / "report.txt").write_text("new\n")
    assert staging.moved(staged / "report.txt", staged, out) == out / "report.txt"
    assert staging.moved(str(staged / "a.png"), staged, out) == str(out / "a.png")
    assert staging.moved("/elsewhere/x", staged, out) == "/elsewhere/x"
    staging.publish(staged, out)
    assert (out / "report.txt").read_text() == "new\n" and not (out / "reproducers").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
