"""Export a recording as a pcap file for Wireshark (link type DLT_USER0 = 147).

Each record is the pseudo-header that protocol/dsnavcon.lua's `dsnavcon_hil` dissector reads,
then bytes off the wire:

    version u8 (1) | kind u8 (0 packet, 1 raw chunk) | direction u8 (0 request, 1 reply)
    | node u8 (catalogue order: 0 mc, 1 supervisor) | stream offset u32 BE | bus length u8
    | bus name | bytes

`per="packet"` (default) writes one record per decoded packet (well-framed, checksum good;
the bytes are the packet as it was on the wire); `per="chunk"` writes one record per raw read,
so stray bytes and corrupt packets are visible too (a packet split across two reads is
reassembled by the dissector, which follows each stream by its offsets). Record times are the
recording's log times, in ns (pcap's nanosecond format); a virtual-clock recording therefore
starts at 1970-01-01.
"""

from __future__ import annotations

import base64
import struct
from pathlib import Path

from hil.capture import reading
from protocol.catalog import default as catalog
from protocol.directions import REQUEST
from protocol.wireshark import LINKTYPE, PSEUDO_HEADER_VERSION

DLT_USER0 = LINKTYPE  # the link type the dissector registers itself for
_PCAP_NS_MAGIC = 0xA1B23C4D
KIND_PACKET = 0
KIND_RAW = 1


def pseudo_header(kind: int, direction: str, node: str, offset: int, bus: str) -> bytes:
    """The record prefix the dissector reads."""
    name = bus.encode("ascii", "replace")[:255]
    node_index = list(catalog().nodes).index(node)
    return (
        struct.pack(
            ">BBBBIB",
            PSEUDO_HEADER_VERSION,
            kind,
            0 if direction == REQUEST else 1,
            node_index,
            offset & 0xFFFFFFFF,
            len(name),
        )
        + name
    )


def packet_bytes(obj: dict) -> bytes:
    """The wire bytes of a recorded (well-framed, checksum-good) packet."""
    data = bytes.fromhex(obj["data"])
    body = bytes([catalog().header, ord(obj["id"]), ord(obj["cmd"]), len(data) + 1]) + data
    return body + bytes([sum(body) & 0xFF])


class PcapWriter:
    """Classic pcap, nanosecond timestamps, one link type."""

    def __init__(self, path: str | Path, linktype: int = DLT_USER0, snaplen: int = 65535) -> None:
        self._f = open(path, "wb")  # noqa: SIM115 - closed by close()
        self._f.write(struct.pack("<IHHiIII", _PCAP_NS_MAGIC, 2, 4, 0, 0, snaplen, linktype))
        self.count = 0

    def write(self, t_ns: int, data: bytes) -> None:
        """One record."""
        sec, ns = divmod(max(t_ns, 0), 1_000_000_000)
        self._f.write(struct.pack("<IIII", sec, ns, len(data), len(data)) + data)
        self.count += 1

    def close(self) -> None:
        """Close the file."""
        self._f.close()

    def __enter__(self) -> PcapWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def export(src: str | Path, dst: str | Path, *, per: str = "packet", bus: str | None = None) -> int:
    """Write `dst` from recording `src`; returns the number of records."""
    if per not in ("packet", "chunk"):
        raise ValueError(f"per must be 'packet' or 'chunk', not {per!r}")
    kinds = ("packet", "unparsed") if per == "packet" else ("raw",)

    def wanted(c) -> bool:
        m = c.metadata
        return m.get("kind") in kinds and (bus is None or m.get("bus") == bus)

    records = []
    for _topic, meta, t, obj in reading.iter_messages(src, wanted):
        if per == "packet":
            head = pseudo_header(
                KIND_PACKET, meta["direction"], meta["node"], obj["offset"], meta["bus"]
            )
            payload = packet_bytes(obj)
        else:
            head = pseudo_header(
                KIND_RAW, meta["direction"], meta["node"], obj["offset"], meta["bus"]
            )
            payload = base64.b64decode(obj["data"])
        records.append((t, meta["bus"], meta["direction"], obj["offset"], head + payload))
    records.sort(key=lambda r: r[:4])
    with PcapWriter(dst) as w:
        for t, _b, _d, _o, data in records:
            w.write(t, data)
        return w.count
