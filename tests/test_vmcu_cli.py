"""`hil sim ...` as hil/cli.py wires it: add_parser(subparsers), then args.func(args)."""

from __future__ import annotations

import argparse
import json

from hil.sim import cli


def _parse(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="hil")
    sub = ap.add_subparsers(dest="command", required=True)
    cli.add_parser(sub)
    return ap.parse_args(argv)


def test_sim_without_realtime_prints_every_output_as_a_json_line(capsys):
    args = _parse(["sim", "probe", "--seconds", "0.05"])
    assert args.func(args) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    pins = {d["pin"] for d in lines if "pin" in d}
    assert {"led1", "led2", "hbridge", "tx"} <= pins
    assert all(d["t_ns"] <= 50_000_000 for d in lines)
    assert any("pwm" in d for d in lines)


def test_sim_dsodo_runs_the_supervisor_on_the_whole_robot(capsys):
    args = _parse(["sim", "dsodo", "--seconds", "0.2"])
    assert args.func(args) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    pins = {d["pin"] for d in lines if "pin" in d}
    assert {"hb", "cs1", "cs2", "txen1", "led1"} <= pins
    heartbeats = [d for d in lines if d.get("pin") == "hb" and d["value"] == "1"]
    # the supervisor's own 1 ms heartbeat, off for its first 10 ticks after the reset
    # (docs/dsodo.md "Watchdog"): from 11 ms on
    assert 185 <= len(heartbeats) <= 190, "the supervisor's own 1 ms heartbeat"
    assert 10_000_000 < heartbeats[0]["t_ns"] < 12_000_000
    assert any(d.get("uart") == 1 for d in lines), "it talks to its controllers"


def test_sim_dsodo_has_no_realtime_mode_yet(capsys):
    args = _parse(["sim", "dsodo", "--realtime"])
    assert args.func(args) == 2
    assert "hil sim dsodo --seconds" in capsys.readouterr().err


def test_pty_without_realtime_is_refused(capsys):
    args = _parse(["sim", "probe", "--pty"])
    assert args.func(args) == 2
    assert "--pty needs --realtime" in capsys.readouterr().err


def _children(pid: int) -> list[int]:
    path = f"/proc/{pid}/task/{pid}/children"
    with open(path) as f:
        return [int(x) for x in f.read().split()]


def _gone(pid: int) -> bool:
    """True once the process has exited (bounded wait: it must go, not go fast)."""
    import os
    import time

    for _ in range(100):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        try:
            with open(f"/proc/{pid}/stat") as f:
                if f.read().split(") ")[1].startswith("Z"):
                    return True
        except FileNotFoundError:
            return True
        time.sleep(0.05)
    return False


def _start_realtime():
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "hil.cli", "sim", "dspid", "--realtime", "--pty"],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert json.loads(proc.stdout.readline())["pty"].startswith("/dev/pts/")
    (board,) = _children(proc.pid)
    return proc, board


def test_terminating_hil_sim_also_ends_the_simulated_board():
    import signal

    proc, board = _start_realtime()
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=10)
    assert _gone(board), "the engine child outlived `hil sim`"


def test_a_board_process_dying_under_hil_sim_is_reported_with_its_cause():
    import os
    import signal
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "hil.cli", "sim", "dspid", "--realtime", "--pty"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert json.loads(proc.stdout.readline())["pty"].startswith("/dev/pts/")
    (board,) = _children(proc.pid)
    os.kill(board, signal.SIGKILL)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 3
    assert "the simulator process killed by signal 9 (SIGKILL)" in err
    assert "Traceback" not in err


def test_closing_the_reader_of_hil_sim_ends_it_and_the_board():
    proc, board = _start_realtime()
    proc.stdout.close()  # as `hil sim ... | head -1` does when head exits
    assert proc.wait(timeout=10) != 0
    assert _gone(board)


def test_unknown_firmware_is_refused_listing_the_built_ones(capsys):
    args = _parse(["sim", "nosuch"])
    assert args.func(args) == 2
    err = capsys.readouterr().err
    assert "no firmware 'nosuch' is built" in err
    assert "firmwares built there: " in err and "dspid" in err and "probe" in err
