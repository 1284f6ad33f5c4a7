"""Record serial lines: one reader thread per port, large non-blocking reads, one recorder.

Each reader waits for the port to become readable, takes the wall-clock time, reads everything
the OS has buffered (up to `read_size`), queues (time, bytes) and then sleeps `coalesce_s` so a
fast line costs a few hundred reads per second instead of one per byte. The OS buffers the line
meanwhile (a UART driver or pty holds far more than `coalesce_s` of line time), so nothing is
lost; the price is timestamp granularity: a chunk's time is that of the read that found it,
at most `coalesce_s` after its first byte arrived. The caller's thread moves the queue into the
Recorder (which is single-threaded) with pump().
"""

from __future__ import annotations

import select
import threading
import time
from collections import deque
from dataclasses import dataclass

import serial

from hil.capture.recorder import Recorder, commit_writing, writing_path
from hil.targets.port_lock import open_exclusive
from protocol.directions import REPLY


@dataclass(frozen=True)
class PortSpec:
    """One serial line to record: pyserial URL, and which bus/direction/node it carries."""

    url: str
    bus: str = "mc"
    direction: str = REPLY
    node: str = "mc"


def open_port(url: str, baud: int) -> serial.SerialBase:
    """Open a pyserial URL for capture: non-blocking reads, and no input lost at open. A device
    path is opened exclusively: port_lock.PortBusy (an OSError) if another process has it."""
    # timeout=0: read() returns at once with whatever the OS has buffered.
    port = serial.serial_for_url(url, baudrate=baud, timeout=0, do_not_open=True)
    if url.startswith("socket://"):
        # pyserial's socket open() reads and drops what the peer has sent so far; for a capture
        # those bytes are the start of the recording. (A tty open flushes only the kernel's
        # input from before the open, which no capture could have seen anyway.)
        port.reset_input_buffer = lambda: None  # type: ignore[method-assign]  # patched on purpose
        try:
            port.open()
        finally:
            del port.reset_input_buffer
    else:
        open_exclusive(port)  # a device: one reader at a time (port_lock.py)
    return port


class PortReader(threading.Thread):
    """Reads one port until stopped or the port fails; chunks go to a shared queue."""

    def __init__(
        self,
        index: int,
        port: serial.SerialBase,
        queue: deque,
        stop: threading.Event,
        *,
        read_size: int = 65536,
        coalesce_s: float = 0.004,
        wait_s: float = 0.1,
    ) -> None:
        super().__init__(name=f"capture-port{index}", daemon=True)
        self.index = index
        self.port = port
        self._q = queue
        self._stop_event = stop
        self._read_size = read_size
        self._coalesce_s = coalesce_s
        self._wait_s = wait_s
        self.error: Exception | None = None
        self.bytes = 0

    def _fileno(self) -> int | None:
        try:
            return self.port.fileno()
        except (AttributeError, NotImplementedError, OSError, serial.SerialException):
            return None

    def run(self) -> None:
        """Thread body: wait, timestamp, read, queue, coalesce."""
        fd = self._fileno()
        port, q, stop = self.port, self._q, self._stop_event
        try:
            while not stop.is_set():
                if fd is not None:
                    ready, _, _ = select.select([fd], [], [], self._wait_s)
                    if not ready:
                        continue
                t = time.time_ns()
                data = port.read(self._read_size)
                if data:
                    q.append((self.index, t, data))
                    self.bytes += len(data)
                    stop.wait(self._coalesce_s)
                elif fd is None:
                    stop.wait(self._coalesce_s)
        except (serial.SerialException, OSError) as e:
            # A closed peer (socket EOF, pty hang-up) ends this reader; the others go on.
            self.error = e


class SerialCapture:
    """Open the ports, run their readers, and move what they read into a Recorder."""

    def __init__(
        self,
        ports: list[PortSpec],
        baud: int,
        recorder: Recorder | None,
        *,
        read_size: int = 65536,
        coalesce_s: float = 0.004,
    ) -> None:
        """Open every port (all or none: on an error the opened ones are closed again); the
        recorder may be attached later, so that a bad port fails before any file is touched."""
        if not ports:
            raise ValueError("at least one port is needed")
        self.specs = ports
        self.recorder = recorder
        self._q: deque = deque()
        self._stop = threading.Event()
        self.ports: list[serial.SerialBase] = []
        try:
            for p in ports:
                self.ports.append(open_port(p.url, baud))
        except (serial.SerialException, ValueError):
            self.close()
            raise
        if recorder is not None:
            self.attach(recorder)
        self.readers = [
            PortReader(i, port, self._q, self._stop, read_size=read_size, coalesce_s=coalesce_s)
            for i, port in enumerate(self.ports)
        ]

    def attach(self, recorder: Recorder) -> None:
        """Record into `recorder` (declares the buses)."""
        self.recorder = recorder
        for p in self.specs:
            recorder.declare_bus(p.bus, p.node)

    def start(self) -> None:
        """Start every reader thread."""
        for r in self.readers:
            r.start()

    def pump(self) -> int:
        """Move queued chunks into the recorder (call from one thread); returns bytes moved."""
        n = 0
        q, rec = self._q, self.recorder
        if rec is None:
            raise RuntimeError("pump() before attach(): the capture has no recorder to write to")
        while q:
            i, t, data = q.popleft()
            spec = self.specs[i]
            rec.raw(spec.bus, spec.direction, t, data)
            n += len(data)
        return n

    @property
    def alive(self) -> bool:
        """True while at least one reader runs."""
        return any(r.is_alive() for r in self.readers)

    def stop(self) -> None:
        """Stop the readers, move what they read, close the ports (the recorder stays open)."""
        self._stop.set()
        for r in self.readers:
            if r.is_alive():
                r.join()
        self.pump()
        self.close()

    def close(self) -> None:
        """Close the ports (the readers must have stopped, or never started)."""
        for p in self.ports:
            try:
                p.close()
            except (serial.SerialException, OSError):
                pass

    @property
    def errors(self) -> list[tuple[str, Exception]]:
        """(url, exception) of every reader that ended on an error."""
        return [(self.specs[r.index].url, r.error) for r in self.readers if r.error is not None]


@dataclass
class CaptureResult:
    """What a capture run did."""

    path: str
    bytes: dict[str, int]  # url -> bytes read
    errors: list[tuple[str, Exception]]
    seconds: float
    messages: int
    chunks: int


def run_capture(
    specs: list[PortSpec],
    baud: int,
    path: str,
    *,
    stop: threading.Event,
    duration_s: float | None = None,
    metadata: dict | None = None,
    view=None,
    pump_every_s: float = 0.02,
    refresh_every_s: float = 0.25,
) -> CaptureResult:
    """Record until `stop` is set, `duration_s` passes or every port has ended; file is valid."""
    meta = {
        "target": "serial",
        "ports": " ".join(s.url for s in specs),
        "baud": baud,
        **(metadata or {}),
    }
    # The ports first: a port that does not open leaves the output untouched.
    cap = SerialCapture(specs, baud, None)
    done = record(
        cap,
        path,
        meta,
        stop=stop,
        duration_s=duration_s,
        view=view,
        pump_every_s=pump_every_s,
        refresh_every_s=refresh_every_s,
    )
    return CaptureResult(
        path=path,
        bytes={cap.specs[r.index].url: r.bytes for r in cap.readers},
        errors=cap.errors,
        seconds=done.seconds,
        messages=done.messages,
        chunks=done.chunks,
    )


@dataclass
class Recorded:
    """What record() wrote."""

    path: str
    seconds: float
    messages: int
    chunks: int


def record(
    source,
    path: str,
    metadata: dict,
    *,
    stop: threading.Event,
    duration_s: float | None = None,
    view=None,
    pump_every_s: float = 0.02,
    refresh_every_s: float = 0.25,
) -> Recorded:
    """Record an opened `source` into `path` (wall clock) until `stop` is set, `duration_s`
    passes or the source has ended; then stop it. The file is valid however the loop ends.

    `source` is what `hil capture` (SerialCapture) and `hil tap` (hil/capture/tap.py) have in
    common: attach(recorder), start(), pump() (moves what its threads read into the recorder,
    from this thread), alive, stop() (ends its threads, pumps the rest, closes its ports) and
    close() (closes its ports when recording could not begin).
    """
    try:
        write_to = writing_path(path)
        rec = Recorder(write_to, metadata=metadata, clock="wall")
    except BaseException:
        source.close()
        raise
    source.attach(rec)
    t0 = time.monotonic()
    last_view = 0.0
    try:
        source.start()
        if view is not None:
            # The ports are open (and their stale input flushed): say so at once.
            view.update(rec.stream_stats(), 0.0, path)
        while not stop.is_set():
            stop.wait(pump_every_s)
            source.pump()
            rec.flush_stale()
            now = time.monotonic()
            if view is not None and now - last_view >= refresh_every_s:
                view.update(rec.stream_stats(), now - t0, path, chunks=rec.chunks_written)
                last_view = now
            if duration_s is not None and now - t0 >= duration_s:
                break
            if not source.alive:
                break
    finally:
        try:
            source.stop()
        finally:
            rec.close()
    commit_writing(write_to, path)  # the capture ended well: it replaces the old file now
    seconds = time.monotonic() - t0
    if view is not None:
        view.update(rec.stream_stats(), seconds, path, final=True, chunks=rec.chunks_written)
    return Recorded(path, seconds, rec.message_count, rec.chunks_written)
