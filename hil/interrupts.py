"""Interrupts that wait for the end of a critical section.

A signal handler that raises (Ctrl-C's KeyboardInterrupt, `hil run`'s SIGTERM) does so between
any two bytecodes of the main thread: in the middle of writing a record to a capture file,
between writing it and counting its bytes, and the file's summary then points at the wrong
offsets (an MCAP file a reader refuses although its writer was closed in a `finally`). Code
that must not be cut there runs inside `critical()`; a handler calls `interrupt(exc)`, which
raises at once outside such a section and at its end inside one.

Only the main thread counts (Python runs signal handlers there); in other threads `critical()`
does nothing, as no handler can interrupt them.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

_depth = 0  # critical sections the main thread is in
_pending: BaseException | None = None  # what a handler raised meanwhile


@contextmanager
def critical() -> Iterator[None]:
    """A section a signal handler's exception does not cut (in the main thread): it is
    raised when the outermost section ends."""
    global _depth, _pending
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0 and _pending is not None:
            exc, _pending = _pending, None
            raise exc


def interrupt(exc: BaseException) -> None:
    """From a signal handler: raise `exc` now, or at the end of the critical section the main
    thread is in (the first one of several interrupts meanwhile wins)."""
    global _pending
    if _depth:
        if _pending is None:
            _pending = exc
        return
    raise exc
