"""A real board on a serial port, selected by any pyserial URL.

`/dev/ttyUSB0`, `socket://127.0.0.1:5000`, `loop://`, `rfc2217://...`: the code is the same
for each (pyserial's URL handlers). The port is read by a thread that time-stamps each chunk
with the wall clock, so a window of the rig collects what arrived during it. Only the bus
takes part: pins, plant and debug variables belong to the board itself.

A board reset over USB makes the adapter vanish for a moment: a read or write then fails,
the port is closed and reopened every `retry_s` until `reconnect_s` have passed, and the
reconnection is reported as a note (the next bytes start a fresh packet stream).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Sequence
from typing import cast

import serial

from hil.targets.base import (
    SERIAL,
    StepInputs,
    StepOutputs,
    Target,
    TargetError,
    TargetNote,
    TxChunk,
)
from hil.targets.port_lock import PortBusy, open_exclusive
from protocol import BAUD

DEFAULT_BAUD = BAUD


class SerialBoardTarget(Target):
    """One motor controller (or a bus of them) behind one serial port."""

    kind = "serial"
    capabilities = frozenset({SERIAL})
    reply_timeout_ms = 50
    rx_timeout_ms = 50

    def __init__(
        self,
        url: str,
        *,
        baud: int = DEFAULT_BAUD,
        mcs: int = 1,
        read_timeout_s: float = 0.02,
        reconnect_s: float = 5.0,
        retry_s: float = 0.1,
    ) -> None:
        super().__init__()
        self.url = url
        self.baud = baud
        self.mc_count = mcs
        self.read_timeout_s = read_timeout_s
        self.reconnect_s = reconnect_s
        self.retry_s = retry_s
        self.reconnects = 0
        self._port: serial.SerialBase | None = None
        self._lock = threading.Lock()
        self._rx: deque[tuple[int, bytes]] = deque()
        self._notes: deque[tuple[int, str]] = deque()
        self._stop = threading.Event()
        self._reader: threading.Thread | None = None
        self._t0 = 0
        self._failure: str | None = None

    @property
    def description(self) -> str:
        """'serial socket://127.0.0.1:5000 @ 57600'."""
        return f"{self.kind} {self.url} @ {self.baud}"

    # ------------------------------------------------------------------ hooks

    def _open_target(self) -> None:
        self._t0 = time.monotonic_ns()
        self._port = self._connect(deadline=time.monotonic() + self.reconnect_s)
        self._stop.clear()
        self._reader = threading.Thread(target=self._read_loop, name="serial-rx", daemon=True)
        self._reader.start()

    def _close_target(self) -> None:
        self._stop.set()
        if self._reader is not None:
            self._reader.join(timeout=2.0)
        with self._lock:
            if self._port is not None:
                try:
                    self._port.close()
                except (OSError, serial.SerialException):
                    pass
                self._port = None

    def _now_ns(self) -> int:
        return time.monotonic_ns() - self._t0

    def _step(self, until_ns: int, inputs: StepInputs, outputs: StepOutputs) -> None:
        if self._failure:
            raise TargetError(self._failure)
        for w in inputs.wire:
            self.write(w.data)
        remaining = (until_ns - self._now_ns()) / 1e9
        if remaining > 0:
            time.sleep(remaining)
        rx = self._rx
        while rx:
            t, data = rx.popleft()
            # A window collects what arrived by its end; when Python runs late the wall
            # clock is ahead of the rig's, and the bytes still belong to this window.
            outputs.tx.append(TxChunk(min(t, until_ns), -1, data))
        while self._notes:
            t, text = self._notes.popleft()
            outputs.notes.append(TargetNote(min(t, until_ns), -1, text))

    # ------------------------------------------------------------------ the port

    def received(self) -> list[tuple[int, bytes]]:
        """The chunks read since the last call, each with its arrival time (ns since open)."""
        out = []
        while self._rx:
            out.append(self._rx.popleft())
        if self._failure:
            raise TargetError(self._failure)
        return out

    def write(self, data: bytes) -> None:
        """Write bytes now; a vanished port is reconnected first (the bytes go after)."""
        for _attempt in range(2):
            port = self._port
            if port is None:
                self._reconnect("port closed", None)
                continue
            try:
                port.write(data)
                return
            except (OSError, serial.SerialException, TypeError, AttributeError, ValueError) as e:
                # TypeError/AttributeError/ValueError: pyserial's handlers on a port that the
                # reader thread closed meanwhile (socket None, fd -1)
                self._reconnect(f"write failed: {e}", port)
        raise TargetError(f"{self.description}: cannot write after reconnecting")

    def late_input_ns(self) -> int:
        """How far behind the wall clock the board took its input since the last call: 0,
        a board's UART takes bytes as they come (the real-time simulator says otherwise)."""
        return 0

    def write_schedule(self, schedule: Sequence[tuple[int, bytes]]) -> list[int]:
        """Write each `(offset_ns, data)` when its offset from now comes, in order; a write
        never goes sooner after the one before than planned (when one goes late, the later
        ones keep their pauses after it). The times the writes went out (ns since open).

        The one place a wall-clock link times a plan's writes: `hil fuzz` on a port calls it
        here, and a rig of the farm runs it in its serving process (ctl/schedule,
        docs/farm.md), next to the port, so the network never moves a pause."""
        check_schedule(schedule)
        start = self._now_ns()
        late = 0
        sent: list[int] = []
        for offset, data in schedule:
            due = start + offset + late
            while (now := self._now_ns()) < due:
                time.sleep((due - now) / 1e9)
            late = max(late, now - start - offset)
            self.write(data)
            sent.append(now)
        return sent

    def _connect(self, deadline: float) -> serial.SerialBase:
        last = ""
        while True:
            try:
                port = serial.serial_for_url(
                    self.url, baudrate=self.baud, timeout=self.read_timeout_s,
                    do_not_open=True,
                )
                open_exclusive(port)  # a device: one user at a time (port_lock.py)
                return port
            except PortBusy as e:
                raise TargetError(f"{self.description}: {e}") from None
            except (OSError, serial.SerialException, ValueError) as e:
                last = str(e)
            if time.monotonic() >= deadline:
                raise TargetError(f"{self.description}: cannot open the port: {last}")
            time.sleep(self.retry_s)

    def _reconnect(self, why: str, failed: serial.SerialBase | None) -> None:
        with self._lock:
            if self._port is not failed:
                return  # the other thread has reconnected already
            old, self._port = self._port, None
            if old is not None:
                try:
                    old.close()
                except (OSError, serial.SerialException):
                    pass
            try:
                self._port = self._connect(deadline=time.monotonic() + self.reconnect_s)
            except TargetError as e:
                self._failure = f"{e} (after: {why})"
                raise
            self.reconnects += 1
            self._notes.append((self._now_ns(), f"reconnected ({why})"))

    def _read_loop(self) -> None:
        while not self._stop.is_set():
            port = self._port
            if port is None:
                time.sleep(self.retry_s)
                continue
            try:
                # serial_for_url's ports all have in_waiting; the stubs type them as SerialBase.
                data = port.read(max(1, cast("serial.Serial", port).in_waiting))
            except (OSError, serial.SerialException, TypeError, AttributeError, ValueError) as e:
                # TypeError/AttributeError/ValueError: pyserial's handlers on a port that the
                # writer closed meanwhile (socket None, fd -1)
                if self._stop.is_set():
                    return
                try:
                    self._reconnect(f"read failed: {e}", port)
                except TargetError:
                    return
                continue
            if data:
                self._rx.append((self._now_ns(), data))


MAX_SCHEDULE_NS = 10_000_000_000  # a case's writes span well under a second


def check_schedule(schedule: Sequence[tuple[int, bytes]]) -> None:
    """ValueError saying what is wrong with a write schedule: a list of `(offset_ns, data)`,
    offsets (ns from the schedule's start) non-negative, in order, within 10 s, data bytes."""
    last = 0
    for i, item in enumerate(schedule):
        if not (isinstance(item, (tuple, list)) and len(item) == 2):
            raise ValueError(f"write schedule entry {i}: {item!r} is no (offset_ns, bytes) pair")
        offset, data = item
        if not isinstance(offset, int) or isinstance(offset, bool):
            raise ValueError(f"write schedule entry {i}: offset {offset!r} is no integer of ns")
        if not isinstance(data, (bytes, bytearray)):
            raise ValueError(f"write schedule entry {i}: data {type(data).__name__} is not bytes")
        if offset < last:
            raise ValueError(f"write schedule entry {i}: offset {offset} ns comes before the "
                             f"previous entry's {last} ns: give the offsets in order, from 0")
        if offset > MAX_SCHEDULE_NS:
            raise ValueError(f"write schedule entry {i}: offset {offset} ns is past "
                             f"{MAX_SCHEDULE_NS // 1_000_000_000} s: split the plan")
        last = offset
