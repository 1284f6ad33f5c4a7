"""One user per serial device: the rig's openers take an exclusive lock, and a second one is
told who holds it.

pyserial's `exclusive=True` puts a `flock(LOCK_EX | LOCK_NB)` on the open device, so two rig
processes that open one port (two `hil tap`, a tap and a `hil capture`, a capture and a serial
target) cannot both read it, which would split the replies between them. The lock is advisory:
a program that does not take it (a terminal emulator) is not kept out. A URL (socket://, loop://,
rfc2217://) is not a local device and takes no lock.

Who holds the lock is read from /proc/locks (the pid of each flock, with the device and inode of
the file it is on) and /proc/PID/cmdline, so the refusal names the process to stop.
"""

from __future__ import annotations

import os
from pathlib import Path


class PortBusy(OSError):
    """The device is already open, exclusively, by another process (named in the message)."""

    def __str__(self) -> str:
        return str(self.strerror)


def is_device(url: str) -> bool:
    """A local device path (the rig locks it), not a pyserial URL."""
    return "://" not in url


def lock_holders(path: str, proc: Path = Path("/proc")) -> list[tuple[int, str]]:
    """(pid, command line) of each process with a flock on the file at `path`."""
    try:
        st = os.stat(path)
        lines = (proc / "locks").read_text(encoding="ascii", errors="replace").splitlines()
    except OSError:
        return []
    want = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    holders = []
    for line in lines:
        # "1: FLOCK  ADVISORY  WRITE 1234 00:1a:6 0 EOF" (a "->" marks a blocked waiter)
        parts = line.split()
        if len(parts) < 6 or parts[1] != "FLOCK" or "->" in parts:
            continue
        pid_text, where = parts[4], parts[5]
        if where != want or not pid_text.isdigit():
            continue
        pid = int(pid_text)
        try:
            raw = (proc / str(pid) / "cmdline").read_bytes()
            cmd = " ".join(a.decode(errors="replace") for a in raw.split(b"\0") if a)
        except OSError:
            cmd = "?"
        holders.append((pid, cmd))
    return holders


def busy_message(path: str) -> str:
    """Why `path` cannot be opened: who holds it, and what to do."""
    holders = lock_holders(path)
    if holders:
        who = "; ".join(f"pid {pid} ({cmd})" for pid, cmd in holders)
        return (f"{path} is in use by {who}: one program at a time reads a serial port; "
                "stop it, or connect to the pty that program offers")
    return (f"{path} is locked by another process: one program at a time reads a serial "
            f"port; find it with `fuser {path}` and stop it")


def open_exclusive(port) -> None:
    """Open a pyserial port made with do_not_open=True; a device path with the lock.
    PortBusy if another process holds it."""
    import errno

    import serial

    if not is_device(port.port):
        port.open()
        return
    port.exclusive = True
    try:
        port.open()
    except serial.SerialException as e:
        if e.errno in (errno.EAGAIN, errno.EWOULDBLOCK):
            raise PortBusy(errno.EBUSY, busy_message(port.port)) from None
        raise
