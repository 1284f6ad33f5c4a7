"""Throughput of the protocol decoders (Python fast and reference, and the C receiver).

    .venv/bin/python bench/protocol_bench.py [--megabytes N] [--json]

Streams are built from a fixed seed, so every run decodes the same bytes:
  (a) back-to-back 10-byte packets ('@' ID Cmd CmdLen=6, 5 data bytes, checksum);
  (b) a supervisor's UART1 traffic: every 10 ms an `A` poll to each motor controller and its
      8-byte reply, a `W` setpoint to each, every 10th cycle an `e` read and its reply, with
      about 0.1 % of the bytes corrupted.
Each figure is also given as a multiple of a 57600-baud line (5760 B/s at 10 bits per byte)
and of a 1-Mbaud line (100 000 B/s). A benchmark prints figures; it asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from protocol import BAUD, BITS_PER_BYTE, Decoder, PacketEvent, ReferenceDecoder, mc  # noqa: E402
from protocol.packet import Packet  # noqa: E402

SEED = 20090225  # Circuit Cellar issue 225, where the article appeared
CHUNK = 4096  # bytes per feed(), as a serial read would hand them over
LINE_57600 = BAUD / BITS_PER_BYTE  # B/s: 8N1 is 10 bits per byte
LINE_1M = 1_000_000 / 10
C_BENCH = ROOT / "build" / "host" / "proto_bench"


def ten_byte_packets(size: int, rnd: random.Random) -> bytes:
    """Back-to-back packets of exactly 10 bytes each."""
    out = bytearray()
    ids = b"12"
    letters = b"WKLPVCA"
    while len(out) < size:
        out += Packet(rnd.choice(ids), rnd.choice(letters), rnd.randbytes(5)).encode()
    return bytes(out)


def supervisor_traffic(size: int, rnd: random.Random, corrupt: float = 0.001) -> bytes:
    """The supervisor's 10 ms cycle on the motor-controller wire, with corrupted bytes."""
    out = bytearray()
    cycle = 0
    while len(out) < size:
        for node in "12":
            out += mc.ReadAll().encode(id=node)
            out += mc.ReadAllReply(
                speed=rnd.randint(-600, 600),
                current=rnd.randint(0, 3000),
                counts=rnd.randint(-1200, 1200),
            ).encode(id=node)
            out += mc.SetSpeed(speed=rnd.randint(-999, 999)).encode(id=node)
            if cycle % 10 == 0:
                out += mc.ReadStatus().encode(id=node)
                out += mc.ReadStatusReply(status=rnd.choice([0, 0, 0, -1, -5])).encode(id=node)
        cycle += 1
    for i in rnd.sample(range(len(out)), int(len(out) * corrupt)):
        out[i] = rnd.randrange(256)
    return bytes(out)


def measure(make, data: bytes, repeat: int) -> float:
    """Best wall time over `repeat` runs of a fresh decoder on data.

    Events are dropped chunk by chunk, as a consumer that handles them as they come would;
    keeping hundreds of thousands alive would time Python's garbage collector instead.
    """
    best = float("inf")
    for _ in range(repeat):
        dec = make()
        feed = dec.feed
        t0 = time.perf_counter()
        for k in range(0, len(data), CHUNK):
            feed(data[k : k + CHUNK])
        best = min(best, time.perf_counter() - t0)
    return best


def packets_in(data: bytes) -> int:
    """How many verified packets the stream holds (what a sniffer reports)."""
    return sum(1 for e in Decoder().feed(data) if isinstance(e, PacketEvent))


def figures(stream: str, decoder: str, nbytes: int, seconds: float, packets: int) -> dict:
    """One result row, in the shape proto_bench prints; packets counts the stream's packets."""
    return {
        "stream": stream,
        "decoder": decoder,
        "bytes": nbytes,
        "seconds": round(seconds, 6),
        "mb_per_s": round(nbytes / seconds / 1e6, 3),
        "packets_per_s": round(packets / seconds),
    }


def c_figures(prog: Path) -> tuple[list[dict], str | None]:
    """proto_bench's JSON lines, or a note on why there are none."""
    if not prog.exists():
        return [], f"{prog} is not built (make -C firmware)"
    try:
        r = subprocess.run([str(prog)], capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.TimeoutExpired) as e:
        return [], f"{prog} did not run: {e}"
    if r.returncode != 0:
        return [], f"{prog} exited {r.returncode}: {r.stderr.strip()[:200]}"
    rows = []
    for line in r.stdout.splitlines():
        if line.strip():
            row = json.loads(line)
            row.setdefault("decoder", "C proto_rx")
            rows.append(row)
    return rows, None


def main(argv: list[str] | None = None) -> int:
    """Build the streams, time the decoders, print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--megabytes", type=float, default=4.0, help="size of each stream (fast)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the best is kept")
    ap.add_argument("--json", action="store_true", help="JSON lines instead of a table")
    ap.add_argument("--c-bench", type=Path, default=C_BENCH, help="the C proto_bench to run")
    args = ap.parse_args(argv)
    size = int(args.megabytes * 1e6)
    rnd = random.Random(SEED)
    streams = {
        "10-byte packets": ten_byte_packets(size, rnd),
        "supervisor mix": supervisor_traffic(size, rnd),
    }
    decoders = {
        "python fast": (Decoder, 1.0),
        "python fast, node mc 1": (lambda: Decoder(node="mc", node_id="1"), 1.0),
        # The byte-at-a-time reference is slower; a tenth of the stream keeps the run short.
        "python reference": (ReferenceDecoder, 0.1),
    }
    rows = []
    for sname, data in streams.items():
        for dname, (make, share) in decoders.items():
            if "node" in dname and sname != "supervisor mix":
                continue  # random 10-byte packets are not motor-controller requests
            part = data[: int(len(data) * share)]
            seconds = measure(make, part, args.repeat)
            rows.append(figures(sname, dname, len(part), seconds, packets_in(part)))
    c_rows, c_note = c_figures(args.c_bench)
    rows += c_rows
    if args.json:
        for row in rows:
            print(json.dumps(row))
        if c_note:
            print(json.dumps({"note": c_note}))
        return 0
    print(f"decoder throughput; feed() chunks of {CHUNK} bytes, best of {args.repeat}, seed {SEED}")
    print(
        f"{'stream':<17} {'decoder':<24} {'bytes':>9} {'MB/s':>7} {'packets/s':>10} "
        f"{'x57600bd':>9} {'x1Mbd':>7}"
    )
    for row in rows:
        bps = row["mb_per_s"] * 1e6
        print(
            f"{row['stream']:<17} {row['decoder']:<24} {row['bytes']:>9} {row['mb_per_s']:>7.2f} "
            f"{row['packets_per_s']:>10} {bps / LINE_57600:>9.0f} {bps / LINE_1M:>7.1f}"
        )
    if c_note:
        print(f"C receiver: {c_note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
