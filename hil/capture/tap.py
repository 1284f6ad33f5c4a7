"""`hil tap`: sit between a client and a serial port, relay both ways and record both.

    client program ──> /dev/pts/N (slave) ══ master ──> tap ──> real port (URL or device)
                  <──                    ══        <──     <──

Opening the tty a client already uses steals the bytes it reads (each byte goes to whichever
reader asks first), so a sniffer must be in the path instead: the tap opens the real port,
creates a pty pair, and the client opens the pty's slave in place of the port. Two relay
threads carry the bytes, one per direction, unchanged and in order; each stamps a read with the
wall clock when the fd became readable, queues it for the recorder and forwards it at once
(the recorder runs in the caller's thread, record() in serial_capture.py, so file I/O never
delays a byte). What the client sends is the `request` direction of the bus, what the port
sends back the `reply` direction, as `hil capture` records a line with two ports.

The pty carries bytes only: no baud (the port stays at the tap's --baud; the client's own baud
setting on the pty is ignored), no break, framing or parity, no modem lines. The slave is put
in raw mode when it is made, so a client that sets nothing (cat, a shell redirect) gets the
bytes untranslated; a client that sets termios itself (pyserial and miniterm set raw) gets
what it asked for, as on a real port.

A client may close the pty and open it again: the tap keeps running. While no client has the
pty open the port's bytes are still recorded but not delivered (as a real port that nobody
has open loses them); they are counted in `undelivered`.
"""

from __future__ import annotations

import contextlib
import errno
import os
import select
import termios
import threading
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path

import serial

from hil.capture.recorder import Recorder
from hil.capture.serial_capture import open_port
from protocol.directions import REPLY, REQUEST  # client -> port, port -> client

LOG_NAME = "tap"  # the /log lines' name (client opened / closed the pty)
# Bytes held for a client that has the pty open but does not read; beyond this the oldest go.
MAX_PENDING = 1 << 20


def make_raw(fd: int) -> None:
    """cfmakeraw(3) on a tty: 8 data bits, no echo, no line editing, no signals, no CR/NL or
    flow-control translation, no output processing."""
    iflag, oflag, cflag, lflag, ispeed, ospeed, cc = termios.tcgetattr(fd)
    iflag &= ~(
        termios.IGNBRK | termios.BRKINT | termios.PARMRK | termios.ISTRIP | termios.INLCR
        | termios.IGNCR | termios.ICRNL | termios.IXON | termios.IXOFF | termios.IXANY
    )
    oflag &= ~termios.OPOST
    lflag &= ~(termios.ECHO | termios.ECHONL | termios.ICANON | termios.ISIG | termios.IEXTEN)
    cflag = (cflag & ~(termios.CSIZE | termios.PARENB)) | termios.CS8
    cc[termios.VMIN], cc[termios.VTIME] = 1, 0
    termios.tcsetattr(fd, termios.TCSANOW, [iflag, oflag, cflag, lflag, ispeed, ospeed, cc])


class ClientPty:
    """The client's side: a pty pair; the client opens `path` (the slave), the tap keeps the
    master. The tap does not hold the slave open, so the master reports a hang-up (POLLHUP)
    exactly while no client has it open; raw mode, set here, stays with the pty."""

    def __init__(self) -> None:
        self.master, slave = os.openpty()
        try:
            self.path = os.ttyname(slave)
            make_raw(slave)
        except OSError:
            os.close(self.master)
            raise
        finally:
            os.close(slave)
        os.set_blocking(self.master, False)

    def client_present(self) -> bool:
        """True while some process has the slave open."""
        p = select.poll()
        p.register(self.master, select.POLLOUT)
        return not any(ev & select.POLLHUP for _fd, ev in p.poll(0))

    def close(self) -> None:
        """Close the master (a client still on the slave sees a hang-up)."""
        with contextlib.suppress(OSError):
            os.close(self.master)


class Tap:
    """The real port and the client's pty, two relay threads, and a queue for the recorder.

    The record() loop of serial_capture.py drives it like a SerialCapture: attach(), start(),
    pump(), alive, stop(), close(). `error` is set when the port failed (it went away): the
    tap is then over.
    """

    def __init__(
        self,
        url: str,
        baud: int,
        *,
        bus: str = "mc",
        node: str = "mc",
        read_size: int = 65536,
        note: Callable[[str], None] | None = None,
    ) -> None:
        """Open the port (pyserial's exceptions on failure), then make the pty."""
        self.url, self.bus, self.node = url, bus, node
        self.port = open_port(url, baud)
        try:
            self.pty = ClientPty()
        except OSError:
            self.port.close()
            raise
        self.recorder: Recorder | None = None
        self._read_size = read_size
        self._note = note or (lambda _msg: None)
        self._q: deque = deque()
        self._stop = threading.Event()
        self.error: Exception | None = None
        self.bytes = {REQUEST: 0, REPLY: 0}
        self.undelivered = 0  # port bytes no client received (none had the pty open)
        self.dropped_unread = 0  # port bytes dropped because the client stopped reading
        self._threads = [
            threading.Thread(target=self._guard, args=(self._to_port,), name="tap-request",
                             daemon=True),
            threading.Thread(target=self._guard, args=(self._to_client,), name="tap-reply",
                             daemon=True),
        ]

    @property
    def path(self) -> str:
        """The pty the client opens."""
        return self.pty.path

    # ------------------------------------------------------------------ record() protocol

    def attach(self, recorder: Recorder) -> None:
        """Record into `recorder` (declares the bus)."""
        self.recorder = recorder
        recorder.declare_bus(self.bus, self.node)

    def start(self) -> None:
        """Start both relay threads."""
        for t in self._threads:
            t.start()

    def pump(self) -> int:
        """Move what the relays read into the recorder (one thread only); returns bytes moved."""
        n = 0
        q, rec = self._q, self.recorder
        if rec is None:
            raise RuntimeError("pump() before attach(): the tap has no recorder to write to")
        while q:
            kind, t, item = q.popleft()
            if kind == "log":
                rec.log(t, item, name=LOG_NAME)
            else:
                rec.raw(self.bus, kind, t, item)
                n += len(item)
        return n

    @property
    def alive(self) -> bool:
        """True while both relays run (one that ends ends the tap)."""
        return all(t.is_alive() for t in self._threads)

    def stop(self, join_s: float = 2.0) -> None:
        """Stop the relays, move what they read, close the port and the pty."""
        self._stop.set()
        for t in self._threads:
            if t.is_alive():
                t.join(join_s)  # a write stuck on a port that takes nothing is left behind
        self.pump()
        self.close()

    def close(self) -> None:
        """Close the port and the pty."""
        with contextlib.suppress(serial.SerialException, OSError):
            self.port.close()
        self.pty.close()

    # ------------------------------------------------------------------ the relays

    def _guard(self, relay: Callable[[], None]) -> None:
        try:
            relay()
        except (serial.SerialException, OSError) as e:
            if not self._stop.is_set():  # closing the port at stop may wake a relay with one
                self.error = e
                self._stop.set()

    def _log(self, text: str) -> None:
        self._q.append(("log", time.time_ns(), text))
        self._note(text)

    def _to_port(self) -> None:
        """Client -> port. The master reads EIO and polls POLLHUP while no client is there; the
        client's last bytes before it closed are still read first."""
        master, stop, q = self.pty.master, self._stop, self._q
        poller = select.poll()
        poller.register(master, select.POLLIN)
        present = False
        while not stop.is_set():
            events = poller.poll(100)
            ev = events[0][1] if events else 0
            if ev & select.POLLIN:
                t = time.time_ns()
                try:
                    data = os.read(master, self._read_size)
                except BlockingIOError:
                    continue
                except OSError as e:
                    if e.errno != errno.EIO:
                        raise
                    data = b""
                if data:
                    if not present:
                        present = True
                        self._log(f"a client opened {self.path}")
                    q.append((REQUEST, t, data))
                    self.bytes[REQUEST] += len(data)
                    self.port.write(data)
                    continue
            if ev & (select.POLLHUP | select.POLLERR) or (ev & select.POLLIN):
                # No client (POLLHUP stays set until one opens the slave): look again soon.
                if present:
                    present = False
                    self._log(f"the client closed {self.path}; waiting for it to open it again")
                stop.wait(0.005)
            elif not present:
                present = True  # a quiet poll: the slave is open, the client just sends nothing
                self._log(f"a client opened {self.path}")

    def _to_client(self) -> None:
        """Port -> client: read whatever the port holds, queue it, hand it to the pty."""
        port, stop, q = self.port, self._stop, self._q
        master = self.pty.master
        try:
            fd = port.fileno()
        except (AttributeError, NotImplementedError, OSError, serial.SerialException):
            fd = None  # loop:// and other fd-less URLs: polled every millisecond
        pending = bytearray()
        while not stop.is_set():
            if fd is not None:
                # Wake for the port's bytes, or for room in the pty when some wait for it.
                readable = bool(select.select([fd], [master] if pending else [], [], 0.1)[0])
            else:
                stop.wait(0.001)
                readable = True
            if readable:
                t = time.time_ns()
                data = port.read(self._read_size)
                if data:
                    q.append((REPLY, t, data))
                    self.bytes[REPLY] += len(data)
                    pending += data
            if pending:
                self._deliver(pending, master)

    def _deliver(self, pending: bytearray, master: int) -> None:
        """Write what the pty takes now; drop it all when no client has the pty open."""
        if not self.pty.client_present():
            self.undelivered += len(pending)
            pending.clear()
            return
        try:
            n = os.write(master, pending)
        except BlockingIOError:
            n = 0
        except OSError as e:
            if e.errno != errno.EIO:  # the client closed between the check and the write
                raise
            self.undelivered += len(pending)
            pending.clear()
            return
        del pending[:n]
        excess = len(pending) - MAX_PENDING
        if excess > 0:
            del pending[:excess]
            self.dropped_unread += excess


# ---------------------------------------------------------------------------- --link


def link_problem(link: str | Path) -> str | None:
    """Why `link` cannot be made the client's stable name (checked before anything opens)."""
    p = Path(link)
    if p.is_symlink():
        return None  # an old tap's link (or anyone's): replaced
    if p.exists():
        return f"--link {link}: exists and is not a symbolic link; it is left alone (remove it, " \
            "or give another name)"
    folder = p.parent
    if not folder.is_dir():
        return f"--link {link}: the folder {folder} does not exist; create it first (mkdir -p " \
            f"{folder})"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"--link {link}: the folder {folder} is not writable"
    return None


def make_link(link: str | Path, target: str) -> None:
    """Point the symbolic link `link` at `target`, replacing an old link in one rename."""
    p = Path(link)
    tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
    with contextlib.suppress(FileNotFoundError):
        tmp.unlink()
    os.symlink(target, tmp)
    try:
        if p.exists() and not p.is_symlink():  # made since link_problem() looked
            raise FileExistsError(f"--link {link}: exists and is not a symbolic link")
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def remove_link(link: str | Path, target: str) -> None:
    """Remove `link` if it still points at `target` (another tap may have taken the name)."""
    with contextlib.suppress(OSError):
        if os.readlink(link) == target:
            os.unlink(link)
