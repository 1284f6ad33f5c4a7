"""Reading a recording back: decoded packet rows (`hil decode`) and per-stream totals (`hil stats`).

Rows come from the channels the recorder wrote (packets, unparsed packets, decoder errors), so
reading never re-decodes bytes; order is by time, then by stream offset, which keeps the
decoder's order for events of the same read.
"""

from __future__ import annotations

import base64
import bisect
import errno
import functools
import inspect
import json
import os
import struct
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader

from hil.capture import mcap_format as fmt
from hil.capture.stream_stats import StreamStats


class RecordingError(ValueError):
    """A recording cannot be read (not MCAP, or truncated: run `hil capture repair`)."""


def _damage_types() -> tuple[type[BaseException], ...]:
    """What a damaged file's bytes can raise, in the readers (the mcap package, zstd, lz4,
    json, base64, struct) and in code that uses what they decoded (a field missing or of
    another type): each is turned into a RecordingError naming the file (damaged())."""
    import zstandard

    return (McapError, ValueError, KeyError, IndexError, TypeError, AttributeError, EOFError,
            struct.error, OverflowError, MemoryError, RecursionError, RuntimeError,
            zstandard.ZstdError)


@contextmanager
def damaged(path: str | Path) -> Iterator[None]:
    """Inside: whatever a damaged recording at `path` makes the code raise comes out as a
    RecordingError with the file, the cause and what to do (an error of the file system, an
    OSError other than EINVAL, stays one)."""
    try:
        yield
    except RecordingError:
        raise
    except OSError as e:
        if e.errno != errno.EINVAL:
            raise  # the file system's (missing, denied, I/O): not the file's bytes
        raise _damage(path, e) from e  # a seek to where a damaged offset points
    except _damage_types() as e:
        raise _damage(path, e) from e


def _damage(path: str | Path, e: BaseException) -> RecordingError:
    what = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__
    return RecordingError(
        f"{path}: a damaged recording ({what[:200]}); if the run was cut short, recover what "
        f"it holds with `hil capture repair {path} -o fixed.mcap`")


def _guarded(fn: Callable[..., Any]) -> Callable[..., Any]:
    """A reader of a path whose damage comes out as RecordingError (generators included)."""
    if inspect.isgeneratorfunction(fn):
        @functools.wraps(fn)
        def gen(path, *args, **kwargs):
            with damaged(path):
                yield from fn(path, *args, **kwargs)
        return gen

    @functools.wraps(fn)
    def call(path, *args, **kwargs):
        with damaged(path):
            return fn(path, *args, **kwargs)
    return call


@dataclass(frozen=True)
class Row:
    """One decoded event of one stream."""

    t_ns: int
    bus: str
    direction: str
    kind: str  # "packet", "unparsed" or "error"
    topic: str
    obj: dict
    node: str = "mc"  # the node kind whose catalogue decoded the stream

    @property
    def offset(self) -> int:
        """Stream offset of the event."""
        return self.obj["offset"]

    def to_json(self) -> str:
        """One JSON line: time, stream, event kind, then the recorded fields."""
        head = {
            "t_ns": self.t_ns,
            "bus": self.bus,
            "direction": self.direction,
            "event": "error" if self.kind == "error" else "packet",
            "name": self.topic.rsplit("/", 1)[-1] if self.kind == "packet" else None,
        }
        if head["name"] is None:
            del head["name"]
        return json.dumps({**head, **self.obj})


# The shortest MCAP file: magic, a header record (opcode, length, two empty strings), a footer
# record (opcode, length, two offsets, a CRC), magic.
_MIN_SIZE = 2 * len(fmt.MAGIC) + (1 + 8 + 4 + 4) + (1 + 8 + 8 + 8 + 4)


def _check_layout(f) -> None:
    """RecordingError unless the file starts and ends with the MCAP magic and can hold a header
    and a footer (the mcap package fails on such files with struct.error or EINVAL)."""
    repair = f"recover what it holds with `hil capture repair {f.name} -o fixed.mcap`"
    size = os.fstat(f.fileno()).st_size
    head = f.read(len(fmt.MAGIC))
    f.seek(0)
    if size == 0:
        raise RecordingError(f"{f.name}: not a readable MCAP file: the file is empty (0 bytes)")
    if not fmt.MAGIC.startswith(head[: len(fmt.MAGIC)]):
        raise RecordingError(
            f"{f.name}: not an MCAP file: it does not start with the MCAP magic "
            f"(89 4d 43 41 50 30 0d 0a; this file starts {head.hex(' ')}); "
            "give a recording written by `hil capture` or `hil demo`"
        )
    if size < _MIN_SIZE:
        raise RecordingError(
            f"{f.name}: not a readable MCAP file: too short ({size} bytes; the smallest MCAP "
            f"file has {_MIN_SIZE}): the recording was cut off at its start and holds no data"
        )
    f.seek(size - len(fmt.MAGIC))
    tail = f.read(len(fmt.MAGIC))
    f.seek(0)
    if tail != fmt.MAGIC:
        raise RecordingError(
            f"{f.name}: not a readable MCAP file: truncated ({size} bytes, it does not end with "
            f"the footer and MCAP magic); {repair}"
        )


def _reader(f):
    _check_layout(f)
    try:
        r = make_reader(f)
        summary = r.get_summary()
    except (McapError, ValueError, EOFError, struct.error, OSError) as e:
        raise RecordingError(
            f"{f.name}: not a readable MCAP file ({e or type(e).__name__}); if the run was cut "
            f"short, recover it with `hil capture repair {f.name} -o fixed.mcap`"
        ) from e
    if summary is None:
        raise RecordingError(f"{f.name}: no summary (truncated?); run `hil capture repair` first")
    return r, summary


@_guarded
def metadata(path: str | Path) -> dict[str, dict[str, str]]:
    """All metadata records of a recording, by name."""
    with open(path, "rb") as f:
        r, _ = _reader(f)
        return {m.name: dict(m.metadata) for m in r.iter_metadata()}


@_guarded
def channels(path: str | Path) -> list[tuple[str, dict[str, str]]]:
    """(topic, channel metadata) of every channel of a recording, in id order."""
    with open(path, "rb") as f:
        _, s = _reader(f)
        return [(c.topic, dict(c.metadata)) for _cid, c in sorted(s.channels.items())]


@_guarded
def time_range(path: str | Path) -> tuple[int, int]:
    """(first, last) message log time in ns."""
    with open(path, "rb") as f:
        _, s = _reader(f)
        st = s.statistics
        return (st.message_start_time, st.message_end_time) if st else (0, 0)


@_guarded
def iter_messages(
    path: str | Path,
    topic_filter=None,
    needles: Callable[[str], tuple[bytes, ...] | None] | None = None,
) -> Iterator[tuple[str, dict, int, dict]]:
    """(topic, channel metadata, log time, decoded JSON) for channels passing topic_filter, in
    log-time order (file order among equal times).

    needles(topic), when given and not None for a channel, keeps only that channel's messages
    whose JSON text holds one of the byte strings: found by a search of each chunk, before
    any message is decoded (a heartbeat pin changes 2000 times a second; its LED neighbours a
    few times).
    """
    with open(path, "rb") as f:
        r, summary = _reader(f)
        wanted = {
            cid: c
            for cid, c in summary.channels.items()
            if topic_filter is None or topic_filter(c)
        }
        if not wanted:
            return
        wanted_needles = {}
        if needles is not None:
            wanted_needles = {cid: n for cid, c in wanted.items() if (n := needles(c.topic))}
        found = _indexed_messages(f, summary, wanted, wanted_needles)
        if found is None:
            # Not laid out as the recorder writes (messages outside chunks, no message index,
            # an unknown compression): the mcap package reads it.
            topics = sorted({c.topic for c in wanted.values()})
            found = []
            for _schema, ch, msg in r.iter_messages(topics=topics, log_time_order=True):
                n = wanted_needles.get(ch.id)
                if ch.id in wanted and (n is None or any(x in msg.data for x in n)):
                    found.append((msg.log_time, ch.id, msg.data))
    for t, cid, data in found:
        c = wanted[cid]
        yield c.topic, c.metadata, t, json.loads(data)


_MSG = struct.Struct("<BQHIQ")  # opcode, length, channel id, sequence, log time
_MSG_DATA = 1 + 8 + 2 + 4 + 8 + 8  # the data after the publish time
_INDEX = struct.Struct("<BQHI")  # MessageIndex: opcode, length, channel id, entries' bytes


def _indexed_messages(
    f, summary, wanted: dict, needles: dict[int, tuple[bytes, ...]]
) -> list[tuple[int, int, bytes]] | None:
    """The wanted channels' messages as (log time, channel id, data), sorted by log time, found
    through each chunk's message index (the mcap package's Python reader costs about 10 us a
    message, and a 75 s whole-robot run has 270 000, most of them pins nobody draws); None
    when the file is not laid out so."""
    stats = summary.statistics
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    if stats is None or (stats.message_count and not chunks):
        return None
    if any(c.compression not in ("", "zstd", "lz4") for c in chunks):
        return None
    counts = stats.channel_message_counts
    if sum(counts.values()) != stats.message_count:
        return None
    out: list[tuple[int, int, bytes]] = []
    indexed = 0
    for ci in chunks:
        mine = [cid for cid in ci.message_index_offsets if cid in wanted]
        if not mine:
            continue
        f.seek(ci.chunk_start_offset)
        buf = f.read(ci.chunk_length + ci.message_index_length)
        try:
            chunk = fmt.parse_chunk(buf, fmt.RawRecord(fmt.OP_CHUNK, 0, 9, ci.chunk_length))
            body = _decompress(chunk)
            for cid in mine:
                at = ci.message_index_offsets[cid] - ci.chunk_start_offset
                op, _length, index_cid, size = _INDEX.unpack_from(buf, at)
                if op != fmt.OP_MESSAGE_INDEX or index_cid != cid:
                    return None
                offsets = struct.unpack_from(f"<{size // 8}Q", buf, at + _INDEX.size)[1::2]
                indexed += len(offsets)
                n = needles.get(cid)
                for off in offsets if n is None else _with_needle(body, offsets, n):
                    op, length, mcid, _seq, log_time = _MSG.unpack_from(body, off)
                    if op != fmt.OP_MESSAGE or mcid != cid:
                        return None
                    out.append((log_time, cid, body[off + _MSG_DATA : off + 9 + length]))
        except (ValueError, struct.error) as e:
            raise RecordingError(f"{f.name}: chunk at {ci.chunk_start_offset}: {e}") from e
    if indexed != sum(counts.get(cid, 0) for cid in wanted):
        return None  # messages outside chunks, or an index that does not cover them
    out.sort(key=lambda m: m[0])  # stable: file order among equal times
    return out


def _with_needle(body: bytes, offsets: tuple[int, ...], needles: tuple[bytes, ...]) -> list[int]:
    """The offsets (sorted) of the messages whose record holds one of the needles."""
    hits: set[int] = set()
    for needle in needles:
        pos = body.find(needle)
        while pos >= 0:
            k = bisect.bisect_right(offsets, pos) - 1
            if k >= 0:
                (length,) = struct.unpack_from("<Q", body, offsets[k] + 1)
                if pos + len(needle) <= offsets[k] + 9 + length:
                    hits.add(offsets[k])
            pos = body.find(needle, pos + 1)
    return sorted(hits)


def _decompress(c: fmt.ChunkRecord) -> bytes:
    if c.compression == "":
        return c.packed
    if c.compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(
            c.packed, max_output_size=c.uncompressed_size
        )
    import lz4.frame

    return lz4.frame.decompress(c.packed)


@_guarded
def rows(
    path: str | Path,
    *,
    bus: str | None = None,
    node_id: str | None = None,
    cmd: str | None = None,
    since_s: float | None = None,
    until_s: float | None = None,
) -> list[Row]:
    """Decoded events of the recording, filtered; times relative to the first message."""
    t_start, _ = time_range(path)

    def wanted(c) -> bool:
        m = c.metadata
        return m.get("kind") in ("packet", "unparsed", "error") and (
            bus is None or m.get("bus") == bus
        )

    out = []
    lo = None if since_s is None else t_start + int(since_s * 1e9)
    hi = None if until_s is None else t_start + int(until_s * 1e9)
    for topic, meta, t, obj in iter_messages(path, wanted):
        if lo is not None and t < lo or hi is not None and t > hi:
            continue
        kind = meta["kind"]
        if node_id is not None and (kind == "error" or obj["id"] != node_id):
            continue
        if cmd is not None and (kind == "error" or obj["cmd"] != cmd):
            continue
        out.append(Row(t, meta["bus"], meta["direction"], kind, topic, obj, meta.get("node", "mc")))
    out.sort(key=lambda r: (r.t_ns, r.bus, r.direction, r.offset))
    return out


def format_rows(rs: list[Row], t0: int) -> str:
    """The packet table: time, stream, offset, ID, Cmd, name and decoded fields."""
    lines = [f"{'time_s':>12}  {'stream':<16} {'offset':>8}  id cmd  {'name':<18} fields"]
    for r in rs:
        o = r.obj
        stream = f"{r.bus}/{r.direction}"
        if r.kind == "error":
            lines.append(
                f"{(r.t_ns - t0) / 1e9:12.6f}  {stream:<16} {o['offset']:>8}  "
                f"error {o['code']} {o['name']}"
            )
            continue
        if r.kind == "unparsed":
            name, fields = "?", f"data={o['data']} ({o['reason']})"
        else:
            name = r.topic.rsplit("/", 1)[-1]
            extra = {k: v for k, v in o.items() if k not in ("offset", "id", "cmd", "data")}
            fields = " ".join(f"{k}={_fmt(v)}" for k, v in extra.items()) or "-"
        lines.append(
            f"{(r.t_ns - t0) / 1e9:12.6f}  {stream:<16} {o['offset']:>8}  "
            f"{o['id']!r:>3} {o['cmd']!r:<4} {name:<18} {fields}"
        )
    return "\n".join(lines)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


@_guarded
def stats(path: str | Path) -> list[StreamStats]:
    """Per bus and direction: bytes, packets per command, errors per code, duration and rate."""
    out: dict[tuple[str, str], StreamStats] = {}

    def wanted(c) -> bool:
        return c.metadata.get("kind") in ("raw", "packet", "unparsed", "error")

    for _topic, meta, t, obj in iter_messages(path, wanted):
        key = (meta["bus"], meta["direction"])
        s = out.get(key)
        if s is None:
            s = out[key] = StreamStats(meta["bus"], meta["direction"], meta.get("node", "mc"))
        kind = meta["kind"]
        if kind == "raw":
            s.add_bytes(t, len(base64.b64decode(obj["data"])))
        elif kind == "error":
            s.errors[(obj["code"], obj["name"])] += 1
        else:
            s.packets[obj["cmd"]] += 1
    return list(out.values())
