"""The CAN mapping of the packet protocol: arbitration ids, segmentation and reassembly.

Classic CAN, 11-bit identifiers:

    arbitration id = base (0x600) + 0x10 * direction + node
        direction 0 = request (to the node), 1 = reply (from the node)
        node      = the packet ID character minus '0' (0..15; '0' is broadcast)

The bytes of one send (normally one packet, 5..68 bytes) are cut into frames of at most 8
bytes: data[0] is a control byte, data[1:] up to 7 payload bytes.

    control = 0x80 first frame | 0x40 last frame | sequence (low nibble, 0 at the first frame)

A packet of n bytes takes ceil(n / 7) frames (68 bytes: 10). CAN itself never reorders the
frames of one identifier and retransmits corrupt ones, so the receiver only has to detect a
lost frame (a sequence gap, a first frame while a message is open, a continuation with none
open) and drop the message it belonged to, as a UART line loses a packet to noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from protocol.directions import DIRECTIONS

BASE_ID = 0x600
DIRECTION_STRIDE = 0x10
MAX_NODE = 15
FRAME_PAYLOAD = 7
FIRST = 0x80
LAST = 0x40
SEQ_MASK = 0x0F


def node_number(node_id: str | int) -> int:
    """Node number 0..15 of an ID character ('0'..'9', and ':'..'?' for 10..15) or int."""
    n = node_id if isinstance(node_id, int) else ord(node_id) - ord("0")
    if not 0 <= n <= MAX_NODE:
        raise ValueError(f"node {node_id!r} has no CAN identifier: use '0'..'9' (or 0..15)")
    return n


def arbitration_id(node_id: str | int, direction: str, base: int = BASE_ID) -> int:
    """The 11-bit identifier of a node's requests or replies."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be 'request' or 'reply', not {direction!r}")
    return base + DIRECTION_STRIDE * DIRECTIONS.index(direction) + node_number(node_id)


def parse_arbitration_id(can_id: int, base: int = BASE_ID) -> tuple[int, str] | None:
    """(node number, direction) of an identifier of this mapping, else None."""
    k = can_id - base
    if not 0 <= k < DIRECTION_STRIDE * len(DIRECTIONS):
        return None
    return k % DIRECTION_STRIDE, DIRECTIONS[k // DIRECTION_STRIDE]


def segment(data: bytes) -> list[bytes]:
    """Frame payloads (control byte + up to 7 bytes) carrying `data`; [] for no bytes."""
    out = []
    n = len(data)
    for k, i in enumerate(range(0, n, FRAME_PAYLOAD)):
        ctrl = k & SEQ_MASK
        if i == 0:
            ctrl |= FIRST
        if i + FRAME_PAYLOAD >= n:
            ctrl |= LAST
        out.append(bytes([ctrl]) + data[i : i + FRAME_PAYLOAD])
    return out


@dataclass
class Lost:
    """A message dropped by the reassembler, and why (the rest of its frames count in)."""

    can_id: int
    reason: str
    bytes_dropped: int


@dataclass
class _Open:
    parts: list[bytes] = field(default_factory=list)
    next_seq: int = 0
    size: int = 0


class Reassembler:
    """Rebuild messages from frames, separately per arbitration id (nodes may interleave).

    After a loss the remaining frames of the broken message are dropped quietly (they count in
    its Lost record) until the next first frame, so one lost frame is one lost message.
    """

    def __init__(self) -> None:
        self._open: dict[int, _Open] = {}
        self._discarding: dict[int, Lost] = {}
        self.lost: list[Lost] = []

    def _lose(self, can_id: int, reason: str, n: int, *, rest_follows: bool) -> None:
        lost = Lost(can_id, reason, n)
        self.lost.append(lost)
        if rest_follows:
            self._discarding[can_id] = lost

    def feed(self, can_id: int, payload: bytes) -> bytes | None:
        """Feed one frame; returns a complete message, or None. Losses go to self.lost."""
        if not payload:
            self._lose(can_id, "empty frame", 0, rest_follows=False)
            return None
        ctrl, body = payload[0], payload[1:]
        seq = ctrl & SEQ_MASK
        cur = self._open.get(can_id)
        if ctrl & FIRST:
            self._discarding.pop(can_id, None)
            if cur is not None:
                self._lose(
                    can_id, "first frame while a message was open", cur.size, rest_follows=False
                )
            if seq != 0:
                self._open.pop(can_id, None)
                self._lose(
                    can_id,
                    f"first frame with sequence {seq}",
                    len(body),
                    rest_follows=not ctrl & LAST,
                )
                return None
            cur = self._open[can_id] = _Open()
        elif cur is None:
            dropping = self._discarding.get(can_id)
            if dropping is not None:
                dropping.bytes_dropped += len(body)
            else:
                self._lose(
                    can_id, "continuation frame with no message open", len(body), rest_follows=True
                )
            if ctrl & LAST:
                self._discarding.pop(can_id, None)
            return None
        elif seq != cur.next_seq:
            del self._open[can_id]
            self._lose(
                can_id,
                f"sequence {seq}, expected {cur.next_seq}: a frame was lost",
                cur.size + len(body),
                rest_follows=not ctrl & LAST,
            )
            return None
        cur.parts.append(body)
        cur.size += len(body)
        cur.next_seq = (seq + 1) & SEQ_MASK
        if ctrl & LAST:
            del self._open[can_id]
            return b"".join(cur.parts)
        return None

    @property
    def open_ids(self) -> list[int]:
        """Identifiers with a message in progress."""
        return sorted(self._open)
