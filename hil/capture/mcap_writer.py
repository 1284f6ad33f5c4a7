"""A fast chunked MCAP writer: small chunks, closed by size or by age, flushed to the file.

A chunk is written out (and the file flushed) as soon as it holds `chunk_size` bytes of records
or its first record is older than `max_chunk_age_s` of wall time, so a run that is killed loses
at most the chunk that was open (and the messages still in the reorder window).

Messages are written in log-time order, as strict readers (`mcap doctor
--strict-message-order`) want: add_message() holds each message in a reorder window of
`reorder_window_ns` of log time and writes it, sorted, once a message `reorder_window_ns`
later has come (the window holds at most twice that span). Producers may hand messages over
up to that much out of order. A message later than that (a wall clock stepped back, a
producer beyond the bound) is still written in order: its log time is raised to the latest
one already written and its publish time keeps the time it was given (`late_messages` counts
them). Each channel's messages carry sequence numbers 1, 2, 3, ... in file order.
"""

from __future__ import annotations

import time
from array import array
from bisect import bisect_right
from operator import itemgetter
from typing import BinaryIO

import zstandard

from hil.capture import mcap_format as fmt
from hil.interrupts import critical

DEFAULT_CHUNK_SIZE = 32 * 1024
DEFAULT_MAX_CHUNK_AGE_S = 0.5
# Producers in this project hand messages over at most a few ms out of order (the rig's 1 ms
# windows, `hil capture`'s reader threads); 100 ms leaves room for a busy host.
DEFAULT_REORDER_WINDOW_NS = 100_000_000

_log_time = itemgetter(0)


def compressor(name: str):
    """A function bytes -> bytes for an MCAP compression name ("zstd", "lz4" or "")."""
    if name == "zstd":
        return zstandard.ZstdCompressor(level=1).compress
    if name == "lz4":
        import lz4.frame

        return lz4.frame.compress
    if name == "":
        return bytes
    raise ValueError(f"unknown MCAP compression {name!r}; use zstd, lz4 or ''")


class McapWriter:
    """Write an MCAP file: schemas, channels, messages in chunks, metadata, then the summary."""

    def __init__(
        self,
        stream: BinaryIO,
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        max_chunk_age_s: float = DEFAULT_MAX_CHUNK_AGE_S,
        compression: str = "zstd",
        profile: str = "",
        library: str = "dsnavcon-hil capture",
        reorder_window_ns: int = DEFAULT_REORDER_WINDOW_NS,
    ) -> None:
        if reorder_window_ns < 0:
            raise ValueError(f"reorder_window_ns must be >= 0, not {reorder_window_ns}")
        self._f = stream
        self._chunk_size = chunk_size
        self._max_age = max_chunk_age_s
        self._compression = compression
        self._compress = compressor(compression)
        self._s = fmt.SummaryState()
        self._body = bytearray()
        self._index: dict[int, array] = {}
        self._chunk_start = 0
        self._chunk_end = 0
        self._chunk_opened = 0.0
        self._pos = 0
        self._finished = False
        self.chunks_written = 0
        # The reorder window: (log time, channel, data) in the order given, not yet written.
        self._window = reorder_window_ns
        self._span = 2 * reorder_window_ns  # the most the window holds
        self._pending: list[tuple[int, int, bytes]] = []
        self._pending_min = 0  # the earliest log time held
        self._pending_since = 0.0  # time.monotonic() when the oldest held message came
        self._latest = 0  # the latest log time given
        self._written = 0  # the latest log time written (log times never go below it)
        # [channel id] -> sequence of its last message written = its messages written so far.
        self._sequence: list[int] = [0]
        self.late_messages = 0
        with critical():
            self._write(fmt.MAGIC + fmt.header(profile, library))

    def _write(self, data: bytes) -> None:
        self._f.write(data)
        self._pos += len(data)

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Register a schema; returns its id."""
        sid = len(self._s.schemas) + 1
        rec = fmt.schema(sid, name, encoding, data)
        self._s.schemas[sid] = rec
        self._append(rec)
        return sid

    def add_channel(
        self, topic: str, message_encoding: str, schema_id: int, meta: dict[str, str] | None = None
    ) -> int:
        """Register a channel; returns its id."""
        cid = len(self._s.channels) + 1
        rec = fmt.channel(cid, schema_id, topic, message_encoding, meta or {})
        self._s.channels[cid] = rec
        self._s.channel_counts[cid] = 0
        self._sequence.append(0)
        self._append(rec)
        return cid

    def _append(self, rec: bytes) -> None:
        if not self._body:
            self._chunk_opened = time.monotonic()
        self._body += rec

    def add_message(self, channel_id: int, log_time: int, data: bytes) -> None:
        """Hand one message over; it is written once the reorder window has passed it."""
        pending = self._pending
        if not pending:
            self._pending_min = log_time
            self._pending_since = time.monotonic()
        elif log_time < self._pending_min:
            self._pending_min = log_time
        pending.append((log_time, channel_id, data))
        if log_time > self._latest:
            self._latest = log_time
            if log_time - self._pending_min > self._span:
                self._release(log_time - self._window)

    def _release(self, up_to: int | None) -> None:
        """Write the held messages with a log time <= up_to (all of them for None), in
        log-time order (the order given among equal times); not cut by Ctrl-C or SIGTERM
        (hil/interrupts.py: the counts, offsets and bytes stay in step)."""
        with critical():
            self._release_now(up_to)

    def _release_now(self, up_to: int | None) -> None:
        pending = self._pending
        pending.sort(key=_log_time)
        n = len(pending) if up_to is None else bisect_right(pending, up_to, key=_log_time)
        if n == 0:
            return
        out, self._pending = pending[:n], pending[n:]
        if self._pending:
            self._pending_min = self._pending[0][0]
            self._pending_since = time.monotonic()
        # The hot loop of the writer: one iteration per message, locals only.
        head = fmt.MESSAGE_HEAD.pack
        sequence = self._sequence
        chunk_size, max_age = self._chunk_size, self._max_age
        monotonic = time.monotonic
        written = self._written
        body, index = self._body, self._index
        for publish_time, channel_id, data in out:
            log_time = publish_time
            if log_time < written:
                log_time = written
                self.late_messages += 1
            else:
                written = log_time
            seq = sequence[channel_id] + 1
            sequence[channel_id] = seq
            if not body:
                self._chunk_opened = monotonic()
            idx = index.get(channel_id)
            if idx is None:
                if not index:
                    self._chunk_start = log_time
                idx = index[channel_id] = array("Q")
            idx.append(log_time)
            idx.append(len(body))
            body += head(fmt.OP_MESSAGE, 22 + len(data), channel_id, seq, log_time, publish_time)
            body += data
            if len(body) >= chunk_size or monotonic() - self._chunk_opened > max_age:
                # Log times only grow: a chunk's first message is its earliest, its last the
                # latest.
                self._chunk_end = log_time
                self._close_chunk()
                body, index = self._body, self._index
        self._s.message_count += n
        self._written = written
        if index:
            self._chunk_end = written

    def add_metadata(self, name: str, values: dict[str, str]) -> None:
        """Write a Metadata record (outside chunks, as the spec requires; the messages in the
        reorder window stay there)."""
        with critical():
            self._close_chunk()
            rec = fmt.metadata(name, values)
            self._s.metadata_index.append((self._pos, len(rec), name))
            self._write(rec)
            self._f.flush()

    def flush(self) -> None:
        """Write every message held in the reorder window, close the open chunk (if it holds a
        message) and flush the file. A message handed over later with an earlier log time
        than those written counts as late."""
        self._release(None)
        self._close_chunk()

    def _close_chunk(self) -> None:
        """Close the open chunk (if it holds a message), write it out and flush the file; not
        cut by Ctrl-C or SIGTERM."""
        with critical():
            self._close_chunk_now()

    def _close_chunk_now(self) -> None:
        if not self._index:
            # Schema and channel records alone wait for the chunk of their first message.
            self._f.flush()
            return
        body = bytes(self._body)
        packed = self._compress(body)
        rec = fmt.chunk(self._chunk_start, self._chunk_end, body, self._compression, packed)
        start = self._pos
        self._write(rec)
        index_start = self._pos
        offsets: dict[int, int] = {}
        parts = []
        pos = index_start
        for cid in sorted(self._index):
            mi = fmt.message_index(cid, self._index[cid].tolist())
            offsets[cid] = pos
            pos += len(mi)
            parts.append(mi)
        self._write(b"".join(parts))
        s = self._s
        if s.chunks:
            s.start_time = min(s.start_time, self._chunk_start)
            s.end_time = max(s.end_time, self._chunk_end)
        else:
            s.start_time, s.end_time = self._chunk_start, self._chunk_end
        s.chunks.append(
            fmt.ChunkInfo(
                start=start,
                start_time=self._chunk_start,
                end_time=self._chunk_end,
                length=len(rec),
                index_offsets=offsets,
                index_length=pos - index_start,
                compression=self._compression,
                compressed_size=len(packed),
                uncompressed_size=len(body),
            )
        )
        self.chunks_written += 1
        self._body = bytearray()
        self._index = {}
        self._f.flush()

    def flush_stale(self) -> None:
        """Call when idle: messages held in the reorder window for more than max_chunk_age_s
        of wall time are written (a quiet line brings no later message to push them out), and
        the open chunk is closed if it is older than that."""
        now = time.monotonic()
        if self._pending and now - self._pending_since > self._max_age:
            self._release(None)
        if self._index and now - self._chunk_opened > self._max_age:
            self._close_chunk()

    @property
    def message_count(self) -> int:
        """Messages added so far (written or still in the reorder window)."""
        return self._s.message_count + len(self._pending)

    def finish(self) -> None:
        """Write the last chunk, DataEnd, the summary and the footer."""
        if self._finished:
            return
        with critical():
            self._finish_now()

    def _finish_now(self) -> None:
        self.flush()
        if self._body:
            # Channels registered after the last message: valid outside chunks too.
            self._write(bytes(self._body))
            self._body = bytearray()
        self._write(fmt.data_end())
        for cid in self._s.channel_counts:
            self._s.channel_counts[cid] = self._sequence[cid]
        self._write(fmt.summary_and_footer(self._pos, self._s))
        self._f.flush()
        self._finished = True
