"""libFuzzer seeds from the shared vectors: fixtures/vectors/*.jsonl -> fixtures/fuzz/corpus/.

Each vector becomes one input in the encoding of firmware/fuzz/fuzz_input.h: a configuration
byte (sniffer or node, its ID), then the stream bytes verbatim, with escapes for the 1 ms ticks
a timed vector implies, its line faults and a literal escape byte. A few extra seeds starve the
main loop for the port harness (queue overflow). The output is deterministic, so a test can
check that the committed corpus is what this module writes.

    python -m hil.fuzz.seeds            rewrite fixtures/fuzz/corpus/{receiver,port}/
    python -m hil.fuzz.seeds --check    exit 1 if the committed corpus is stale
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hil import locations
from protocol.catalog import default

ROOT = Path(__file__).resolve().parents[2]
VECTORS = ROOT / "fixtures" / "vectors"
CORPUS = ROOT / "fixtures" / "fuzz" / "corpus"
HARNESSES = ("receiver", "port")

# firmware/fuzz/fuzz_input.h
ESC = 0xE5
OP_FRAMING = 0x10
OP_OVERRUN = 0x11
OP_QUEUE_OVERFLOW = 0x12
OP_STARVE = 0x13
OP_FEED = 0x14
MAX_TICKS_PER_OP = 8
NODE_CODES = {None: 0, "mc": 1, "supervisor": 2}


def config_byte(node: str | None, node_id: str | None, uart2: bool = False) -> int:
    """The first input byte: node kind, its ID ('1' + n % 9) and the UART2 status offset."""
    idx = 0 if node_id is None else (ord(node_id) - ord("1")) % 9
    return NODE_CODES[node] | (idx << 2) | (0x40 if uart2 else 0)


def escape(data: bytes) -> bytes:
    """Stream bytes with the escape byte doubled."""
    return data.replace(bytes((ESC,)), bytes((ESC, ESC)))


def ticks(n: int) -> bytes:
    """n ticks as control sequences."""
    out = bytearray()
    while n > 0:
        k = min(n, MAX_TICKS_PER_OP)
        out += bytes((ESC, k - 1))
        n -= k
    return bytes(out)


def _node_args(args: list[str]) -> tuple[str | None, str | None]:
    node = node_id = None
    for flag, value in zip(args, args[1:], strict=False):
        if flag == "--node":
            node = value
        elif flag == "--id":
            node_id = value
    return node, node_id


def encode_vector(vector: dict, tick_us: int) -> bytes:
    """One vector (a line of fixtures/vectors/*.jsonl) as a fuzz input."""
    node, node_id = _node_args(vector["args"])
    out = bytearray((config_byte(node, node_id),))
    if not vector["timed"]:
        return bytes(out + escape(bytes.fromhex(vector["input_hex"])))
    last_us = 0
    for line in vector["input"]:
        t = line["t_us"]
        out += ticks(t // tick_us - last_us // tick_us)
        last_us = t
        raw = bytes.fromhex(line.get("hex", "").replace(" ", ""))
        fault = line.get("fault")
        if fault == "framing":
            out += bytes((ESC, OP_FRAMING)) + raw
        elif fault == "overrun":
            out += bytes((ESC, OP_OVERRUN))
        elif fault == "rx_queue_overflow":
            out += bytes((ESC, OP_QUEUE_OVERFLOW))
        else:
            out += escape(raw)
    return bytes(out)


def _starvation_seeds() -> dict[str, bytes]:
    """The port harness' own seeds: bursts into a starved main loop, around each node's queue
    size (the catalogue's rx_queue_size per node)."""
    cat = default()
    seeds = {}
    for node, node_id, burst_hex, status_hex in (
        ("mc", "1", "40314801b9", "40316501d6"),  # '@' '1' 'H' 01 sum (halt); read status
        ("supervisor", "1", "40314101b3", "40316501d6"),  # read mean; read status
    ):
        size = cat.nodes[node].rx_queue_size
        halt, status = bytes.fromhex(burst_hex), bytes.fromhex(status_hex)
        prefix = "" if node == "mc" else f"{node}_"
        for n in (size - 2, size - 1, size, size + 9):
            burst = (halt * (n // len(halt) + 1))[:n]
            seeds[f"starve_burst_{prefix}{n}"] = (
                bytes((config_byte(node, node_id), ESC, OP_STARVE))
                + escape(burst)
                + bytes((ESC, OP_FEED))
                + status
            )
    seeds["starve_across_timeout"] = (
        bytes((config_byte("mc", "1"), ESC, OP_STARVE)) + b"@1" + ticks(7) + bytes((ESC, OP_FEED))
    )
    seeds["uart2_offset_checksum_then_status"] = (
        bytes((config_byte("supervisor", "5", uart2=True),))
        + bytes.fromhex("40355703012cfa")
        + bytes.fromhex("40356501d9")
    )
    return seeds


def build_corpus() -> dict[str, dict[str, bytes]]:
    """Every seed file: harness -> file name -> content."""
    tick_us = default().tick_us
    common: dict[str, bytes] = {}
    for path in sorted(VECTORS.glob("*.jsonl")):
        for raw in path.read_text().splitlines():
            if raw.strip():
                v = json.loads(raw)
                common[f"{path.stem}__{v['name']}"] = encode_vector(v, tick_us)
    port = dict(common)
    port.update(_starvation_seeds())
    return {"receiver": common, "port": port}


def main(argv: list[str] | None = None) -> int:
    """Write (or --check) the committed libFuzzer corpus."""
    ap = argparse.ArgumentParser(prog="python -m hil.fuzz.seeds",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="fail if the corpus on disk is stale")
    ap.add_argument("--out", type=Path, default=CORPUS, help="corpus root (default %(default)s)")
    args = ap.parse_args(argv)
    try:
        locations.require_checkout("python -m hil.fuzz.seeds (fixtures/vectors -> the corpus)")
    except locations.NotACheckout as e:
        print(f"hil.fuzz.seeds: {e}", file=sys.stderr)
        return 2
    stale = []
    for harness, files in build_corpus().items():
        d = args.out / harness
        on_disk = {p.name: p.read_bytes() for p in d.glob("*")} if d.is_dir() else {}
        if args.check:
            if on_disk != files:
                stale.append(harness)
            continue
        d.mkdir(parents=True, exist_ok=True)
        for name in set(on_disk) - set(files):
            (d / name).unlink()
        for name, content in files.items():
            if on_disk.get(name) != content:
                (d / name).write_bytes(content)
        print(f"{d}: {len(files)} seeds")
    if stale:
        print(f"stale libFuzzer corpus for {', '.join(stale)}: run python -m hil.fuzz.seeds",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
