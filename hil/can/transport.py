"""A byte transport over CAN, so a target can speak the packet protocol on a CAN bus.

Same shape as a serial line: send(bytes) and recv(timeout) -> bytes. A "master" (the
supervisor's side) sends requests to one node and hears that node's replies; a "node" does the
opposite. Only python-can's `virtual` interface is used in this project's tests.
"""

from __future__ import annotations

import time
from collections import deque

import can

from hil.can import mapping
from protocol.directions import REPLY, REQUEST


class CanByteTransport:
    """Carry protocol bytes to and from one node over a python-can bus."""

    def __init__(
        self,
        bus: can.BusABC,
        node_id: str | int,
        *,
        role: str = "master",
        base: int = mapping.BASE_ID,
    ) -> None:
        if role not in ("master", "node"):
            raise ValueError(f"role must be 'master' or 'node', not {role!r}")
        self.bus = bus
        send_dir, recv_dir = (REQUEST, REPLY) if role == "master" else (REPLY, REQUEST)
        self.tx_id = mapping.arbitration_id(node_id, send_dir, base)
        self.rx_id = mapping.arbitration_id(node_id, recv_dir, base)
        self._rx = mapping.Reassembler()
        self._ready: deque[bytes] = deque()

    @property
    def lost(self) -> list[mapping.Lost]:
        """Messages the receiver dropped because a frame was missing."""
        return self._rx.lost

    def send(self, data: bytes) -> None:
        """Send bytes (normally one whole packet) as a sequence of frames."""
        for payload in mapping.segment(bytes(data)):
            self.bus.send(
                can.Message(arbitration_id=self.tx_id, data=payload, is_extended_id=False)
            )

    def recv(self, timeout: float | None = None) -> bytes:
        """The bytes of the next complete message, or b"" when `timeout` s pass first."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self._ready:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            msg = self.bus.recv(left)
            if msg is None:
                return b""
            if msg.arbitration_id != self.rx_id or msg.is_extended_id or msg.is_error_frame:
                continue
            done = self._rx.feed(msg.arbitration_id, bytes(msg.data))
            if done:
                self._ready.append(done)
            elif deadline is not None and time.monotonic() >= deadline:
                return b""
        return self._ready.popleft()
