"""Interrupts wait for the end of a critical section (hil/interrupts.py), so a capture file
is never cut between writing a record and counting its bytes."""

from __future__ import annotations

import io
import signal
import threading

import pytest

from hil import interrupts
from hil.capture.mcap_writer import McapWriter
from hil.capture.reading import time_range


class Stop(Exception):
    pass


@pytest.fixture
def handler():
    """SIGUSR2 raises Stop through interrupts.interrupt, as `hil run`'s SIGTERM does."""
    old = signal.signal(signal.SIGUSR2, lambda s, f: interrupts.interrupt(Stop()))
    yield
    signal.signal(signal.SIGUSR2, old)


def test_outside_a_critical_section_the_interrupt_is_raised_at_once(handler):
    with pytest.raises(Stop):
        signal.raise_signal(signal.SIGUSR2)


def test_inside_one_it_waits_for_the_end_of_the_outermost(handler):
    done = []
    with pytest.raises(Stop):
        with interrupts.critical():
            with interrupts.critical():
                signal.raise_signal(signal.SIGUSR2)
                signal.raise_signal(signal.SIGUSR2)  # a second one meanwhile: one raise
                done.append("inner")
            done.append("outer")
    assert done == ["inner", "outer"]
    with interrupts.critical():  # nothing is left pending: the next section ends quietly
        pass


def test_in_another_thread_a_critical_section_defers_nothing(handler):
    inside = threading.Event()
    leave = threading.Event()

    def other() -> None:
        with interrupts.critical():
            inside.set()
            leave.wait(10)

    t = threading.Thread(target=other)
    t.start()
    inside.wait(10)
    try:
        with pytest.raises(Stop):  # the main thread is in no section: raised here, at once
            signal.raise_signal(signal.SIGUSR2)
    finally:
        leave.set()
        t.join(10)


def test_an_interrupt_during_a_chunk_write_leaves_a_readable_capture(handler, tmp_path):
    """The signal comes while the writer writes a chunk (from the stream's write): the chunk
    is written and counted whole, and the finished file reads."""
    buf = io.BytesIO()
    signals = []

    class Interrupting(io.BytesIO):
        def write(self, data):  # type: ignore[override]
            n = buf.write(data)
            if len(data) > 100 and not signals:  # the chunk record, not the magic and header
                signals.append(len(data))  # the signal comes once the bytes are written
                signal.raise_signal(signal.SIGUSR2)
            return n

        def flush(self) -> None:
            pass

    w = McapWriter(Interrupting(), chunk_size=10**6, reorder_window_ns=0)
    cid = w.add_channel("t", "json", w.add_schema("s", "jsonschema", b"{}"))
    for i in range(50):
        w.add_message(cid, 1000 + i, b'{"i": %d}' % i)
    with pytest.raises(Stop):
        w.flush()  # the interrupt is raised after the chunk, not inside it
    assert signals
    w.finish()
    path = tmp_path / "interrupted.mcap"
    path.write_bytes(buf.getvalue())
    assert time_range(path) == (1000, 1049)
