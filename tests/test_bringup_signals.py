"""A bring-up station stopped by a signal: every running board's record ends ABORTED (no
false diagnosis, no yield counted), and nothing of the station lives on or writes after it
is gone — its slots' processes and their engines included, whatever ended it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import pytest

from hil.bringup.station import Station, open_slots, quiet_openhtf
from hil.engine.process import engine_program, node_object

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(
    not (node_object("dspid").exists() and engine_program().exists()),
    reason="dspid or the engine is not built (make -C firmware)",
)

SERIALS = ["SN-S001", "SN-S002", "SN-S003", "SN-S004"]


def _records(out: Path, batch: str) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted((out / batch).glob("SN-*.json"))]


@pytest.mark.parametrize("workers", ["threads", "processes"])
def test_an_abort_mid_phase_ends_every_running_board_aborted_with_its_record(tmp_path,
                                                                            workers):
    quiet_openhtf()
    station = Station(open_slots(2), SERIALS[:2], out_dir=tmp_path, batch="A1",
                      workers=workers)
    sent = []

    def stop_once_testing(view):  # the operator's Ctrl-C while the boards are under test
        if view.phase is not None and not sent:
            sent.append(view.phase)
            # from a thread of its own, as aborting_on() does (this runs in a phase's thread,
            # which the abort ends)
            sig = signal.SIGINT if workers == "threads" else signal.SIGTERM
            threading.Thread(target=station.abort, args=(sig,)).start()

    station.status.subscribe(stop_once_testing)
    results = station.run()
    assert sent, "no phase started"
    assert [r.outcome for r in results] == ["ABORTED", "ABORTED"], [r.message for r in results]
    for r in results:
        assert "no verdict" in r.message or "stopped" in r.message, r.message
        assert "what to check" not in r.message and "hung" not in r.message
    recs = _records(tmp_path, "A1")
    assert recs and {r["outcome"] for r in recs} == {"ABORTED"}
    summary = json.loads((tmp_path / "A1" / "batch_summary.json").read_text())
    assert (summary["boards"], summary["aborted_runs"], summary["yield"]) == (0, len(recs), None)
    assert not [p for p in (tmp_path / "A1").iterdir() if p.name.startswith(".")]
    assert all(not p.is_alive() for p in station.processes)


# ------------------------------------------------------------------ the command, killed


def _marked(mark: str) -> dict[int, str]:
    """The processes that carry `mark` in their environment: pid -> command."""
    found = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if mark.encode() not in (d / "environ").read_bytes():
                continue
            state = (d / "stat").read_text().rsplit(") ", 1)[1][0]
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if state != "Z":
            found[int(d.name)] = cmd
    return found


def _written(folder: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in folder.rglob("*") if p.is_file()}


def _station(tmp_path: Path, mark: str) -> subprocess.Popen:
    env = {**os.environ, "HIL_GHOST_MARK": mark}
    args = [sys.executable, "-m", "hil.cli", "bringup", "run", "--workers", "processes",
            "--slots", "4", "--out", str(tmp_path / "out")]
    for sn in SERIALS:
        args += ["--serial", sn]
    return subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for_engines(mark: str, n: int, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + 60
    while sum("engine" in c for c in _marked(mark).values()) < n:
        if proc.poll() is not None or time.monotonic() > deadline:
            pytest.skip(f"the station never had {n} engines at once (exit {proc.poll()}): "
                        "the boards were done before the signal could come")
        time.sleep(0.01)


@pytest.mark.parametrize("engines_running", [1, 3])
def test_a_sigkilled_station_leaves_no_slot_nor_engine_and_nothing_is_written_after(
        tmp_path, engines_running):
    mark = uuid.uuid4().hex
    proc = _station(tmp_path, mark)
    _wait_for_engines(mark, engines_running, proc)
    proc.kill()
    proc.wait(30)
    deadline = time.monotonic() + 10
    while _marked(mark) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _marked(mark) == {}, "ghosts: the station's slots or engines lived on"
    out = tmp_path / "out"
    before = _written(out) if out.exists() else {}
    time.sleep(2)  # what a ghost would write meanwhile
    assert (_written(out) if out.exists() else {}) == before


def test_sigterm_stops_the_station_with_143_and_leaves_nothing_running(tmp_path):
    mark = uuid.uuid4().hex
    proc = _station(tmp_path, mark)
    _wait_for_engines(mark, 2, proc)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and "SIGTERM: stopping the slots" in err, err
    assert "aborted" in out, out
    time.sleep(0.5)
    assert _marked(mark) == {}
    folder = tmp_path / "out"
    assert not [p for p in folder.rglob("*") if p.name.endswith((".tmp", ".partial"))]
    for rec in [json.loads(p.read_text()) for p in folder.rglob("SN-*.json")]:
        assert rec["outcome"] in ("ABORTED", "PASS"), rec["outcome"]
