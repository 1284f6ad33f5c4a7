"""Record CAN buses: `hil capture --can INTERFACE:CHANNEL` (docs/capture.md, "Recording CAN").

Each bus is opened with python-can (`can.Bus(interface=..., channel=...)`) and filters that
pass only the identifiers of the protocol's mapping (hil/can/mapping.py: 11-bit, base 0x600,
32 identifiers), so the interface (or python-can, for interfaces that filter in software)
drops every other frame before Python sees it. A `can.Notifier` per bus runs python-can's
reader thread and hands each frame to a `can.Listener` that stamps it and queues it; the
recording thread moves the queue into the Recorder through a CanTap (hil/can/recording.py),
which writes every frame to /can/<channel> and the packets they carry to bus <channel>.

A `CanCapture` is a source for `record()` (hil/capture/serial_capture.py): attach, start,
pump, alive, stop, close; `Sources` joins it with a SerialCapture so one file holds both.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import can

from hil.can import mapping
from hil.can.recording import CanTap
from hil.capture.recorder import Recorder

ID_BITS = 11
STANDARD_MASK = (1 << ID_BITS) - 1
IDENTIFIERS = mapping.DIRECTION_STRIDE * len(mapping.DIRECTIONS)  # 0x600..0x61f: 32 ids
# A frame stamped by the interface further than this from the host's clock is stamped with
# the host's clock when it is taken instead (an interface whose clock starts at its power-on).
WALL_CLOCK_SLACK_NS = 60 * 1_000_000_000
DRAIN_MAX = 100_000  # frames taken from a bus at the stop, at most (a bus that never pauses)
NOTIFIER_TIMEOUT_S = 0.1  # how long python-can's reader waits in recv(): stop() waits for it


class CanSpecError(ValueError):
    """A --can value that names no bus python-can can open; the message says how to fix it."""


@dataclass(frozen=True)
class CanSpec:
    """One CAN bus to record: a python-can interface and channel (`virtual:vcan0`)."""

    interface: str
    channel: str

    @property
    def text(self) -> str:
        """The spec as given on the command line."""
        return f"{self.interface}:{self.channel}"

    @classmethod
    def parse(cls, text: str) -> CanSpec:
        """`INTERFACE:CHANNEL`, the interface one python-can knows; CanSpecError otherwise."""
        interface, sep, channel = text.partition(":")
        if not sep or not interface or not channel:
            raise CanSpecError(
                f"--can {text!r}: write INTERFACE:CHANNEL, a python-can interface and its "
                "channel, e.g. --can socketcan:can0 or --can virtual:vcan0"
            )
        if interface not in can.interfaces.VALID_INTERFACES:
            raise CanSpecError(
                f"--can {text!r}: python-can has no interface {interface!r}; it knows "
                f"{', '.join(sorted(can.interfaces.VALID_INTERFACES))}"
            )
        return cls(interface, channel)


def identifier_filters(base: int = mapping.BASE_ID) -> list[dict[str, Any]]:
    """python-can `can_filters` passing exactly the mapping's identifiers base..base+31 (both
    directions of nodes 0..15) as standard 11-bit frames: the range cut into aligned blocks
    of a power of two, one id/mask pair each (one filter when base is a multiple of 32)."""
    if base < 0 or base + IDENTIFIERS - 1 > STANDARD_MASK:
        raise ValueError(
            f"base 0x{base:x}: the mapping's 32 identifiers must fit 11 bits; give a base "
            f"0..0x{STANDARD_MASK - IDENTIFIERS + 1:x}"
        )
    filters = []
    lo, hi = base, base + IDENTIFIERS
    while lo < hi:
        size = lo & -lo if lo else 1 << ID_BITS
        while size > hi - lo:
            size >>= 1
        filters.append({"can_id": lo, "can_mask": STANDARD_MASK & ~(size - 1), "extended": False})
        lo += size
    return filters


def open_bus(spec: CanSpec, base: int = mapping.BASE_ID) -> can.BusABC:
    """The bus of `spec` with the mapping's filters; CanSpecError (what, how to fix) when it
    does not open. Options python-can reads from its configuration (bitrate, ...) apply."""
    try:
        return can.Bus(interface=spec.interface, channel=spec.channel,
                       can_filters=identifier_filters(base))
    except (can.CanError, OSError, ValueError, ImportError, TypeError) as e:
        raise CanSpecError(
            f"--can {spec.text}: the bus does not open ({type(e).__name__}: {e}); check that the "
            f"channel exists and is up (socketcan: `ip link show {spec.channel}`) and that the "
            "interface's driver is installed"
        ) from e


class _Queueing(can.Listener):
    """Frames from python-can's reader thread into a queue (deque appends are thread-safe);
    the first error of the bus is kept for the recording thread."""

    def __init__(self, index: int, queue: deque[tuple[int, int, can.Message]]) -> None:
        self.index = index
        self._q = queue
        self.error: Exception | None = None
        self.frames = 0

    def on_message_received(self, msg: can.Message) -> None:
        now = time.time_ns()
        t = round(msg.timestamp * 1e9) if msg.timestamp else 0
        if abs(t - now) > WALL_CLOCK_SLACK_NS:
            t = now
        self._q.append((self.index, t, msg))
        self.frames += 1

    def on_error(self, exc: Exception) -> None:
        if self.error is None:
            self.error = exc


class CanCapture:
    """Open CAN buses and record them (a source for record(); see the module docstring)."""

    def __init__(self, specs: list[CanSpec], *, node: str = "mc",
                 base: int = mapping.BASE_ID) -> None:
        """Open every bus, all or none (on an error the opened ones are shut down again), so
        a bad bus fails before any file is touched."""
        if not specs:
            raise ValueError("at least one CAN bus is needed")
        names = [s.channel for s in specs]
        if len(set(names)) != len(names):
            raise CanSpecError(
                f"--can {' '.join(s.text for s in specs)}: two buses on one channel name would "
                "share one recorded bus; give each --can its own channel"
            )
        self.specs = specs
        self.node = node
        self.base = base
        self._q: deque[tuple[int, int, can.Message]] = deque()
        self.buses: list[can.BusABC] = []
        try:
            for s in specs:
                self.buses.append(open_bus(s, base))
        except CanSpecError:
            self.close()
            raise
        self.listeners = [_Queueing(i, self._q) for i in range(len(specs))]
        self.notifiers: list[can.Notifier] = []
        self.taps: list[CanTap] = []
        self._dead: set[int] = set()

    def attach(self, recorder: Recorder) -> None:
        """Record into `recorder` (declares one bus per channel)."""
        self.taps = [CanTap(recorder, s.channel, node=self.node, base=self.base)
                     for s in self.specs]

    def start(self) -> None:
        """Start python-can's reader (a Notifier) on every bus."""
        self.notifiers = [can.Notifier(bus, [lst], timeout=NOTIFIER_TIMEOUT_S)
                          for bus, lst in zip(self.buses, self.listeners, strict=True)]

    def pump(self) -> int:
        """Move the queued frames into the recorder (call from one thread); returns frames.
        A bus whose reader failed is stopped here (its reader cannot stop itself)."""
        n = 0
        q = self._q
        while q:
            i, t, msg = q.popleft()
            self.taps[i].frame(t, msg)
            n += 1
        for i, lst in enumerate(self.listeners):
            if lst.error is not None and i not in self._dead and i < len(self.notifiers):
                self._dead.add(i)
                self.notifiers[i].stop(timeout=2 * NOTIFIER_TIMEOUT_S + 1)
        return n

    @property
    def alive(self) -> bool:
        """True while at least one bus is read without an error."""
        return len(self._dead) < len(self.buses)

    def stop(self) -> None:
        """Stop the readers, take what the buses still hold (frames received before the stop
        that python-can's reader had not taken yet), move it all into the recorder and shut
        the buses down (the recorder stays open)."""
        for nt in self.notifiers:
            nt.stop(timeout=2 * NOTIFIER_TIMEOUT_S + 1)
        for i, (bus, lst) in enumerate(zip(self.buses, self.listeners, strict=True)):
            if i in self._dead or i >= len(self.notifiers):
                continue
            try:
                for _ in range(DRAIN_MAX):
                    msg = bus.recv(0)
                    if msg is None:
                        break
                    lst.on_message_received(msg)
            except (can.CanError, OSError) as e:
                lst.on_error(e)
        self.pump()
        self.close()

    def close(self) -> None:
        """Shut the buses down (the readers must have stopped, or never started)."""
        for bus in self.buses:
            try:
                bus.shutdown()
            except (can.CanError, OSError):
                pass

    @property
    def frames(self) -> dict[str, int]:
        """Frames received per bus (INTERFACE:CHANNEL), the filters' rejects not counted."""
        return {s.text: lst.frames for s, lst in zip(self.specs, self.listeners, strict=True)}

    @property
    def errors(self) -> list[tuple[str, Exception]]:
        """(INTERFACE:CHANNEL, exception) of every bus whose reader failed."""
        return [(s.text, lst.error) for s, lst in zip(self.specs, self.listeners, strict=True)
                if lst.error is not None]


class Source(Protocol):
    """What record() drives (hil/capture/serial_capture.py)."""

    def attach(self, recorder: Recorder) -> None: ...
    def start(self) -> None: ...
    def pump(self) -> int: ...
    @property
    def alive(self) -> bool: ...
    def stop(self) -> None: ...
    def close(self) -> None: ...


class Sources:
    """Several sources recorded into one file as one (serial ports and CAN buses)."""

    def __init__(self, sources: Sequence[Source]) -> None:
        self.sources = list(sources)

    def attach(self, recorder: Recorder) -> None:
        """Attach every source."""
        for s in self.sources:
            s.attach(recorder)

    def start(self) -> None:
        """Start every source."""
        for s in self.sources:
            s.start()

    def pump(self) -> int:
        """Pump every source; the total moved."""
        return sum(s.pump() for s in self.sources)

    @property
    def alive(self) -> bool:
        """True while one of them is."""
        return any(s.alive for s in self.sources)

    def stop(self) -> None:
        """Stop every source (each one even when another fails)."""
        errors: list[BaseException] = []
        for s in self.sources:
            try:
                s.stop()
            except BaseException as e:  # noqa: BLE001 - re-raised below, after the others
                errors.append(e)
        if errors:
            raise errors[0]

    def close(self) -> None:
        """Close every source."""
        for s in self.sources:
            s.close()

