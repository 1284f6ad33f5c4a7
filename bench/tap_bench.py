"""`hil tap` latency: request/reply round trips with the tap in the path against without it.

    .venv/bin/python bench/tap_bench.py [--round-trips 2000] [--sim-round-trips 200]

1. Echo: the "port" is a pty whose other end a separate process echoes byte for byte. A
   pyserial client writes a 5-byte packet and reads the 5 bytes back, N times: straight on the
   port's pty ("direct"), then through `hil tap --port <that pty>` on the tap's pty ("tap").
   The tap adds one process hop and a second pty each way; the difference of the two is what
   the tap costs a round trip.
2. Simulator (`--sim-round-trips 0` skips it): the same against `hil sim dspid --realtime
   --pty`, a `R` (read version) request and its 29-byte reply, which at 57600 baud takes 5 ms
   of line time and is paced by the simulator's 1 ms slices: the tap's cost beside a real
   exchange.

Prints median, 90th and 99th percentile per mode; the test suite asserts nothing on these.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import serial

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from protocol import BAUD  # noqa: E402
from protocol.packet import Packet  # noqa: E402

# A pty pair; the first line is the slave's path; everything read on the master is echoed.
ECHO = r"""
import os, select, sys, tty
m, s = os.openpty()
tty.setraw(s)
print(os.ttyname(s), flush=True)
while True:
    select.select([m], [], [])
    data = os.read(m, 4096)
    while data:
        data = data[os.write(m, data):]
"""


def round_trips(path: str, request: bytes, reply_len: int, n: int) -> list[float]:
    """n round trips on `path`: write `request`, read `reply_len` bytes; seconds each."""
    times = []
    with serial.Serial(path, BAUD, timeout=2) as port:
        for _ in range(max(3, n // 50)):  # warm up (first opens, page faults)
            port.write(request)
            port.read(reply_len)
        for _ in range(n):
            t0 = time.perf_counter()
            port.write(request)
            got = port.read(reply_len)
            times.append(time.perf_counter() - t0)
            if len(got) != reply_len:
                raise SystemExit(f"{path}: {len(got)} of {reply_len} reply bytes in 2 s")
    return times


def first_reply_length(path: str, request: bytes) -> int:
    """Ask until the board answers (it boots first); the length of its whole reply."""
    with serial.Serial(path, BAUD, timeout=0.5) as port:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            port.write(request)
            reply = port.read(64)  # a version reply is whole well within 0.5 s
            if reply:
                return len(reply)
    raise SystemExit(f"{path}: no reply to {request!r} in 30 s")


def start_tap(port: str, out: Path) -> tuple[subprocess.Popen, str]:
    tap = subprocess.Popen(
        [sys.executable, "-m", "hil.cli", "tap", "--port", port, "-o", str(out)],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    line = tap.stdout.readline()
    if not line:
        raise SystemExit(f"hil tap did not start: {tap.communicate(timeout=10)[1]}")
    return tap, json.loads(line)["pty"]


def stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()


def compare(port: str, request: bytes, reply_len: int, n: int, tmp: Path, label: str) -> None:
    direct = round_trips(port, request, reply_len, n)
    tap, pty = start_tap(port, tmp / f"{label}.mcap")
    try:
        tapped = round_trips(pty, request, reply_len, n)
    finally:
        stop(tap)
    print(f"\n{label}: {n} round trips, {len(request)} B request, {reply_len} B reply")
    print(f"  {'mode':8} {'median':>10} {'p90':>10} {'p99':>10}")
    for mode, t in (("direct", direct), ("tap", tapped)):
        q = statistics.quantiles(t, n=100)
        print(f"  {mode:8} {statistics.median(t) * 1e6:8.0f} us {q[89] * 1e6:7.0f} us "
              f"{q[98] * 1e6:7.0f} us")
    added = statistics.median(tapped) - statistics.median(direct)
    print(f"  the tap adds {added * 1e6:.0f} us to the median round trip "
          f"({added * 1e6 / 2:.0f} us each way)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--round-trips", type=int, default=2000)
    ap.add_argument("--sim-round-trips", type=int, default=200)
    args = ap.parse_args()
    request = Packet("9", "R").encode()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        echo = subprocess.Popen([sys.executable, "-c", ECHO], stdout=subprocess.PIPE, text=True)
        try:
            compare(echo.stdout.readline().strip(), request, len(request), args.round_trips,
                    tmp, "echo")
        finally:
            stop(echo)
        if args.sim_round_trips > 0:
            sim = subprocess.Popen(
                [sys.executable, "-m", "hil.cli", "sim", "dspid", "--realtime", "--pty"],
                cwd=ROOT, stdout=subprocess.PIPE, text=True,
            )
            try:
                sim_pty = json.loads(sim.stdout.readline())["pty"]
                reply_len = first_reply_length(sim_pty, request)
                compare(sim_pty, request, reply_len, args.sim_round_trips, tmp, "hil sim dspid")
            finally:
                stop(sim)


if __name__ == "__main__":
    main()
