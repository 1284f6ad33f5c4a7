"""Real-time mode: the probe on a pty, talked to with pyserial like a board (loopback only)."""

from __future__ import annotations

import json
import select
import subprocess
import sys

import serial

from protocol import BAUD


def test_pty_mode_prints_its_pty_then_echoes_through_it():
    proc = subprocess.Popen([sys.executable, "-m", "hil.cli", "sim", "probe", "--realtime",
                             "--pty"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 20)
        assert ready, "no first line from the real-time sim"
        first = json.loads(proc.stdout.readline())
        port = serial.Serial(first["pty"], BAUD, timeout=10)
        port.write(b"ping")
        assert port.read(4) == b"ping"
        port.close()
        line = json.loads(proc.stdout.readline())
        while "late_ns" in line:  # the process ran late on a busy host: it says so, then goes on
            line = json.loads(proc.stdout.readline())
        assert set(line) == {"t_ns", "pin", "value"}
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    assert proc.returncode == 0
