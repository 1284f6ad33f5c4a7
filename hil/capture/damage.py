"""Seeded damage to a file's bytes: what a flipped bit on a disk, a cut transfer or a stray
write makes of a recording (or of any file the rig reads), to prove that every reader refuses
it cleanly (tests/test_readers_survive_damage.py, bench/reader_damage_bench.py).

`damaged(data, rng)` returns one damaged copy and says what was done to it; the same seed gives
the same copies.
"""

from __future__ import annotations

import random
from pathlib import Path

# Values a stomped length or count field is set to: the largest, zero, one past 2^32, and a
# terabyte (each a reader must refuse without trying to allocate it).
_STOMPS = (b"\xff" * 8, b"\x00" * 8, (2**32 + 1).to_bytes(8, "little"),
           (2**40).to_bytes(8, "little"))

KINDS = ("bit flips", "truncation", "length stomp", "byte", "swapped blocks", "duplicated block")


def damaged(data: bytes, rng: random.Random) -> tuple[bytes, str]:
    """One damaged copy of `data` (at least 16 bytes) and a description of the damage."""
    if len(data) < 16:
        raise ValueError(f"damaged() needs at least 16 bytes to damage, got {len(data)}")
    b = bytearray(data)
    kind = rng.choice(KINDS)
    if kind == "bit flips":
        flips = [(rng.randrange(len(b)), rng.randrange(8)) for _ in range(rng.randint(1, 4))]
        for i, bit in flips:
            b[i] ^= 1 << bit
        return bytes(b), f"{kind} at " + ", ".join(f"{i}.{bit}" for i, bit in flips)
    if kind == "truncation":
        n = rng.randrange(len(b))
        return bytes(b[:n]), f"{kind} to {n} bytes"
    if kind == "length stomp":
        i = rng.randrange(len(b) - 8)
        value = rng.choice(_STOMPS)
        b[i:i + 8] = value
        return bytes(b), f"{kind} at {i}: {value.hex()}"
    if kind == "byte":
        i = rng.randrange(len(b))
        b[i] = rng.randrange(256)
        return bytes(b), f"{kind} {b[i]:#04x} at {i}"
    n = rng.randint(1, max(1, len(b) // 8))
    i, j = sorted(rng.sample(range(len(b) - n), 2)) if len(b) - n > 2 else (0, 0)
    if kind == "swapped blocks" and j >= i + n:
        b[i:i + n], b[j:j + n] = b[j:j + n], b[i:i + n]
        return bytes(b), f"{kind} of {n} bytes at {i} and {j}"
    b[j:j] = b[i:i + n]
    return bytes(b), f"duplicated block of {n} bytes from {i} at {j}"


def sample_recording(path: Path, compression: str = "zstd") -> bytes:
    """A small recording (about 10-20 kB) with every kind of message the readers know, a few of
    each, written to `path`; its bytes."""
    from hil import pins
    from hil.capture.recorder import Recorder
    from protocol.directions import REPLY, REQUEST
    from protocol.nodes import mc as cmds
    from protocol.packet import Packet

    rec = Recorder(path, metadata={"target": "damage"}, clock="virtual",
                   compression=compression)
    rec.declare_bus("uart1", node="mc")
    t = 0
    for k in range(12):
        rec.raw("uart1", REQUEST, t, cmds.ReadSpeed().packet("1").encode())
        t += 1_000_000
        # a stray byte after each reply: the decoder's error channel too
        reply = Packet(ord("1"), ord("V"), bytes([k, 1])).encode()
        rec.raw("uart1", REPLY, t, reply + b"\x00")
        rec.pin(t, "mc1", pins.LED1, k & 1)
        rec.pwm(t, "mc1", 0.25 * (k % 4))
        rec.plant(t, "mc1", speed_mm_s=10.0 * k)
        t += 1_000_000
    rec.verdict(t, "speed", "pass", value=1.0)
    rec.log(t, "done")
    rec.close()
    return path.read_bytes()


def read_everything(path: Path, pcap: Path) -> None:
    """What the commands read of a recording: rows, stats, metadata, a pcap (written to
    `pcap`), the viewer's run data. RecordingError if it is damaged; nothing else."""
    from hil.capture import reading, run_data
    from hil.capture.pcap_export import export

    reading.rows(path)
    reading.stats(path)
    reading.metadata(path)
    with reading.damaged(path):
        export(path, str(pcap))
        run_data.load(path)
