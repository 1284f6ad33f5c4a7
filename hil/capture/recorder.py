"""The capture recorder: one small API that any producer (simulator, serial port, CAN) calls.

    with Recorder("run.mcap", metadata={"target": "sim", "seed": "1"}) as rec:
        rec.declare_bus("mc", node="mc")
        rec.raw("mc", "request", t_ns, b"@1W\\x03\\x01\\x2c\\xf8")
        rec.pin(t_ns, "mc1", "LED2", 1)

Callers give bytes only: the recorder runs the protocol's streaming Decoder per bus and
direction itself and writes the packets it finds as typed JSON channels, one schema per command
and direction, named and scaled from the catalogue. Times are integer nanoseconds, virtual time
in the simulator, wall clock (since the Unix epoch) on real ports; metadata says which.

Not thread-safe: call it from one thread (the capture command funnels its reader threads into
one).
"""

from __future__ import annotations

import base64
import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from hil import locations
from hil.capture import json_text, packet_fields, schemas
from hil.capture.mcap_writer import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_MAX_CHUNK_AGE_S,
    DEFAULT_REORDER_WINDOW_NS,
    McapWriter,
)
from hil.capture.stream_stats import StreamStats
from protocol import directions
from protocol.catalog import default as catalog
from protocol.decoder import Decoder, ErrorEvent

CLOCKS = ("virtual", "wall")
RUN_METADATA = "dsnavcon.run"


def git_revision(cwd: Path | str | None = None) -> str:
    """`git describe --always --dirty` of the working tree (default: the rig's checkout), or
    "" outside a repository (an installed package has none)."""
    if cwd is None:
        cwd = locations.checkout()
        if cwd is None:
            return ""
    try:
        out = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.TimeoutExpired):
        return ""
    return out.stdout.strip() if out.returncode == 0 else ""


def writing_path(path: str | Path) -> str:
    """Where a recording of `path` is written: `path` itself when it does not exist yet (so a
    killed recorder leaves a file there for `hil capture repair`), else a new temporary file
    (`NAME.XXXX.partial`) in the same folder, which commit_writing() puts in its place when the
    recording ends well: a recording that fails or is killed keeps the old file whole."""
    p = Path(path)
    if not p.exists():
        return str(path)
    fd, tmp = tempfile.mkstemp(prefix=f"{p.name}.", suffix=".partial", dir=p.parent or ".")
    os.close(fd)
    return tmp


def commit_writing(write_to: str, path: str | Path) -> None:
    """A recording made at writing_path(path) replaces `path` (with the old file's mode)."""
    if write_to != str(path):
        shutil.copymode(path, write_to)  # mkstemp made it private
        os.replace(write_to, path)


def discard_writing(write_to: str, path: str | Path) -> None:
    """A recording that could not begin: its temporary file goes (the old file stays)."""
    if write_to != str(path):
        Path(write_to).unlink(missing_ok=True)


class _Stream:
    """One bus+direction: its decoder, byte offset, time base and channels."""

    def __init__(self, bus: str, direction: str, node: str, timeouts: bool) -> None:
        self.bus = bus
        self.direction = direction
        self.node = node
        self.decoder = Decoder()
        self.offset = 0
        self.timeouts = timeouts
        self.t0: int | None = None  # ns at decoder time 0
        self.t_us = 0  # the decoder's clock, never moved backwards
        self.stats = StreamStats(bus, direction, node)
        self.prefix = f"/bus/{bus}/{direction}"
        # Channel metadata lets a reader tell the stream and its catalogue without parsing topics.
        self.meta = {"bus": bus, "direction": direction, "node": node}
        self.raw_channel = 0  # channel ids start at 1: 0 = not registered yet


class Recorder:
    """Write one MCAP recording; see the module docstring."""

    def __init__(
        self,
        path: str | Path,
        metadata: dict[str, Any] | None = None,
        *,
        clock: str = "virtual",
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        max_chunk_age_s: float = DEFAULT_MAX_CHUNK_AGE_S,
        compression: str = "zstd",
        reorder_window_ns: int = DEFAULT_REORDER_WINDOW_NS,
    ) -> None:
        if clock not in CLOCKS:
            raise ValueError(f"clock must be one of {CLOCKS}, not {clock!r}")
        self.path = Path(path)
        self.clock = clock
        self._file = open(self.path, "wb")  # noqa: SIM115 - closed by close()
        self._w = McapWriter(
            self._file,
            chunk_size=chunk_size,
            max_chunk_age_s=max_chunk_age_s,
            compression=compression,
            profile="",
            library="dsnavcon-hil capture",
            reorder_window_ns=reorder_window_ns,
        )
        self._schema_ids: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._streams: dict[tuple[str, str], _Stream] = {}
        self._lookup: dict[tuple[str, str], _Stream] = {}  # also under the direction aliases
        self._bus_nodes: dict[str, tuple[str, bool | None]] = {}
        self._pin_heads: dict[tuple[str, str], tuple[int, str]] = {}
        self._closed = False
        meta = {
            "clock": clock,
            "time_unit": "ns",
            "protocol_version": str(catalog().constants["version"]),
        }
        if metadata:
            meta.update({k: str(v) for k, v in metadata.items()})
        meta.setdefault("git_revision", git_revision())
        self._w.add_metadata(RUN_METADATA, meta)

    # ------------------------------------------------------------------ plumbing

    def _channel(
        self, topic: str, schema_name: str, schema: dict | None = None, meta: dict | None = None
    ) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            sid = self._schema_ids.get(schema_name)
            if sid is None:
                body = schema if schema is not None else schemas.FIXED[schema_name]
                sid = self._w.add_schema(
                    schema_name, schemas.SCHEMA_ENCODING, schemas.encode_schema(body)
                )
                self._schema_ids[schema_name] = sid
            cid = self._w.add_channel(topic, schemas.MESSAGE_ENCODING, sid, meta)
            self._channels[topic] = cid
        return cid

    def _put(self, topic: str, schema_name: str, t_ns: int, obj: dict) -> None:
        cid = self._channels.get(topic)
        if cid is None:
            cid = self._channel(topic, schema_name)
        self._w.add_message(cid, t_ns, json_text.obj(obj).encode())

    def _stream_channel(self, s: _Stream, kind: str, schema_name: str) -> int:
        cid = self._channel(f"{s.prefix}/{kind}", schema_name, None, {**s.meta, "kind": kind})
        if kind == "raw":
            s.raw_channel = cid
        return cid

    def _put_stream(self, s: _Stream, kind: str, schema_name: str, t_ns: int, obj: dict) -> None:
        cid = self._channels.get(f"{s.prefix}/{kind}") or self._stream_channel(s, kind, schema_name)
        self._w.add_message(cid, t_ns, json_text.obj(obj).encode())

    def declare_bus(self, bus: str, node: str = "mc", *, timeouts: bool | None = None) -> None:
        """Say which node kind's catalogue decodes a bus; timeouts default to clock == virtual.

        Timeouts are judged from the arrival times given to raw(); on a real port the OS
        delivers bytes in bursts (USB latency), so they are off by default there.
        """
        if node not in catalog().nodes:
            raise ValueError(
                f"unknown node kind {node!r}; the catalogue has {list(catalog().nodes)}"
            )
        self._bus_nodes[bus] = (node, timeouts)

    def _stream(self, bus: str, direction: str) -> _Stream:
        s = self._lookup.get((bus, direction))
        if s is not None:
            return s
        canon = directions.canonical(direction)  # ValueError for an unknown one
        s = self._streams.get((bus, canon))
        if s is None:
            node, timeouts = self._bus_nodes.get(bus, ("mc", None))
            if timeouts is None:
                timeouts = self.clock == "virtual"
            s = self._streams[(bus, canon)] = _Stream(bus, canon, node, timeouts)
        self._lookup[(bus, direction)] = s
        return s

    # ------------------------------------------------------------------ bus traffic

    def raw(self, bus: str, direction: str, t_ns: int, data: bytes) -> None:
        """Bytes that arrived on a bus in one direction at t_ns (one read, one message)."""
        if not data:
            return
        s = self._stream(bus, direction)
        cid = s.raw_channel or self._stream_channel(s, "raw", "dsnavcon.RawChunk")
        text = f'{{"offset":{s.offset},"data":"{base64.b64encode(data).decode("ascii")}"}}'
        self._w.add_message(cid, t_ns, text.encode())
        s.offset += len(data)
        s.stats.add_bytes(t_ns, len(data))
        self._tick(s, t_ns)
        self._events(s, t_ns, s.decoder.feed(data))

    def fault(
        self, bus: str, direction: str, t_ns: int, name: str, byte: int | None = None
    ) -> None:
        """A line fault at the UART (framing with its byte, overrun, rx_queue_overflow)."""
        s = self._stream(bus, direction)
        self._tick(s, t_ns)
        if name == "framing" and byte is None:
            s.offset += 1  # delivered (it counts in every offset) but its value is unknown
        elif byte is not None:
            # The byte was delivered by the line (it counts in every offset) and then dropped.
            self._put_stream(
                s,
                "raw",
                "dsnavcon.RawChunk",
                t_ns,
                {"offset": s.offset, "data": base64.b64encode(bytes([byte])).decode("ascii")},
            )
            s.offset += 1
            s.stats.add_bytes(t_ns, 1)
        self._events(s, t_ns, s.decoder.fault(name, byte=byte))

    def advance(self, bus: str, direction: str, t_ns: int) -> None:
        """Time passed with no byte: lets the decoder report a timeout (virtual clock)."""
        self._tick(self._stream(bus, direction), t_ns)

    def _tick(self, s: _Stream, t_ns: int) -> None:
        """Apply the decoder's 1 ms ticks due by t_ns (timeouts on): a timeout they decide is
        written at the time of its tick."""
        t_us = self._decoder_time(s, t_ns)
        if t_us is None:
            return
        events = s.decoder.advance(t_us)
        t0 = s.t0 or 0  # _decoder_time set it
        for ev in events:
            self._events(s, t0 + (t_us if ev.t_us is None else ev.t_us) * 1000, (ev,))

    def _decoder_time(self, s: _Stream, t_ns: int) -> int | None:
        if not s.timeouts:
            return None
        if s.t0 is None:
            # Virtual time already starts at 0; wall time is made relative to the first byte.
            s.t0 = 0 if self.clock == "virtual" else t_ns
        # A wall clock may step back, and producers of two streams may interleave their calls:
        # the decoder's time only moves forward.
        s.t_us = max(s.t_us, (t_ns - s.t0) // 1000)
        return s.t_us

    def _events(self, s: _Stream, t: int, events) -> None:
        """Write decoded events at t: the time of the read (or fault) that completed them."""
        for ev in events:
            if isinstance(ev, ErrorEvent):
                s.stats.errors[(ev.code, ev.name)] += 1
                s.stats.recent.append((ev.offset, "error", ev.code, ev.name))
                cid = self._channels.get(f"{s.prefix}/error") or self._stream_channel(
                    s, "error", "dsnavcon.DecodeError"
                )
                name = json_text.jstr(ev.name)
                text = f'{{"offset":{ev.offset},"code":{ev.code},"name":{name}}}'
                self._w.add_message(cid, t, text.encode())
            else:
                self._packet(s, t, ev)

    def _packet(self, s: _Stream, t_ns: int, ev) -> None:
        cmd, data = ev.cmd, ev.data
        hexdata = data.hex()
        s.stats.packets[chr(cmd)] += 1
        s.stats.recent.append((ev.offset, "packet", ev.id, cmd, hexdata))
        lay = packet_fields.layout(s.node, cmd, s.direction)
        char = json_text.CHAR
        head = f'{{"offset":{ev.offset},"id":{char[ev.id]},"cmd":{char[cmd]},"data":"{hexdata}"'
        if lay is None:
            reason = f"no {s.direction} '{chr(cmd)}' in the {s.node} catalogue"
        else:
            try:
                tail = json_text.members(lay.decode(data))
            except packet_fields.LengthMismatch as e:
                reason = f"{lay.command.name}: {e}"
            else:
                topic = s.prefix + "/" + lay.command.name
                cid = self._channels.get(topic)
                if cid is None:
                    meta = {**s.meta, "kind": "packet"}
                    cid = self._channel(topic, lay.schema_name, schemas.command_schema(lay), meta)
                self._w.add_message(cid, t_ns, (head + tail + "}").encode())
                return
        cid = self._channels.get(f"{s.prefix}/unparsed") or self._stream_channel(
            s, "unparsed", "dsnavcon.Packet"
        )
        text = head + ',"reason":' + json_text.jstr(reason) + "}"
        self._w.add_message(cid, t_ns, text.encode())

    # ------------------------------------------------------------------ board and run

    def pin(self, t_ns: int, node: str, pin: str, level: int | str) -> None:
        """A pin of a node changed: level 0/1, or "z" (high impedance, stored as -1)."""
        self.pins(((t_ns, node, pin, level),))

    def pins(self, changes: Iterable[tuple[int, str, str, int | str]]) -> None:
        """Many pin changes, (t_ns, node, pin, level) each, written in the order given (as
        pin() would; a heartbeat pin changes 2000 times a second, so this loop is lean)."""
        heads = self._pin_heads
        add = self._w.add_message
        for t_ns, node, pin, level in changes:
            head = heads.get((node, pin))
            if head is None:
                topic = f"/node/{node}/pins"
                cid = self._channels.get(topic) or self._channel(topic, "dsnavcon.PinEvent")
                text = f'{{"node":{json_text.jstr(node)},"pin":{json_text.jstr(pin)},"level":'
                head = heads[(node, pin)] = (cid, text)
            lv = -1 if level in ("z", "Z") else int(level)
            add(head[0], t_ns, f"{head[1]}{lv}}}".encode())

    def pwm(self, t_ns: int, node: str, duty: float, pdc: int | None = None) -> None:
        """PWM duty (0..1; 0.5 = stop in locked anti-phase), optionally the raw PDC1."""
        topic = "/node/" + node + "/pwm"
        cid = self._channels.get(topic) or self._channel(topic, "dsnavcon.PwmDuty")
        text = '{"node":' + json_text.jstr(node) + ',"duty":' + json_text.value(float(duty))
        if pdc is not None:
            text += f',"pdc":{int(pdc)}'
        self._w.add_message(cid, t_ns, (text + "}").encode())

    def plant(self, t_ns: int, node: str, **values: float) -> None:
        """Plant state around a node: speed_mm_s, current_ma, position_counts, duty, hbridge
        (any of them; the schema dsnavcon.PlantState allows no others)."""
        self._put(f"/node/{node}/plant", "dsnavcon.PlantState", t_ns, {"node": node, **values})

    def debug_vars(self, t_ns: int, node: str, values: dict[str, float]) -> None:
        """Firmware debug variables read through the debug interface."""
        self._put(f"/node/{node}/debug", "dsnavcon.DebugVars", t_ns, {"node": node, **values})

    def pose(
        self, t_ns: int, x_mm: float, y_mm: float, theta_deg: float, source: str | None = None
    ) -> None:
        """Robot pose in the field frame (x forward at the start, y left, theta counter-clockwise).

        Without `source`, on /robot/pose (what older captures hold: ground truth or odometry,
        unsaid). With a source ("truth": the simulation's kinematics or an external
        measurement; "odometry": what the robot believes), on /robot/pose/<source> with a
        "source" field, so one capture holds both.
        """
        obj: dict[str, float | str] = {
            "x_mm": float(x_mm), "y_mm": float(y_mm), "theta_deg": float(theta_deg)}
        topic = "/robot/pose"
        if source is not None:
            if not source or "/" in source:
                raise ValueError(f"pose source {source!r}: a name such as truth or odometry")
            obj["source"] = source
            topic += "/" + source
        self._put(topic, "dsnavcon.Pose", t_ns, obj)

    def field_map(
        self,
        t_ns: int,
        cells: list[list[int]],
        *,
        x_shift: int | None = None,
        y_shift: int | None = None,
    ) -> None:
        """The field map: rows ([y][x]) of cell values 0..15 (50x50 on the robot).

        x_shift / y_shift, when known (the supervisor's `$` replies carry them): the array
        index of the field's first column / row (firmware/dsodo/fieldmap.h), so a viewer can
        unwrap the map and place it in the field frame.
        """
        height, width = len(cells), len(cells[0]) if cells else 0
        text = "".join("".join(f"{v & 0xF:x}" for v in row) for row in cells)
        obj: dict = {"width": width, "height": height, "cells": text}
        if x_shift is not None:
            obj["x_shift"] = int(x_shift)
        if y_shift is not None:
            obj["y_shift"] = int(y_shift)
        self._put("/robot/map", "dsnavcon.FieldMap", t_ns, obj)

    def verdict(self, t_ns: int, name: str, verdict: str, detail: str = "", **values: Any) -> None:
        """The verdict of a test or fuzz case (pass, fail, error, skip) with free values."""
        obj: dict = {"name": name, "verdict": verdict, "detail": detail}
        if values:
            obj["values"] = values
        self._put("/verdict", "dsnavcon.Verdict", t_ns, obj)

    def log(
        self,
        t_ns: int,
        message: str,
        *,
        level: str = "info",
        name: str = "",
        file: str = "",
        line: int = 0,
    ) -> None:
        """A firmware or harness log line as foxglove.Log."""
        if level not in schemas.LOG_LEVELS:
            raise ValueError(f"log level {level!r}: use one of {', '.join(schemas.LOG_LEVELS)}")
        obj = {
            "timestamp": {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000},
            "level": schemas.LOG_LEVELS[level],
            "message": message,
            "name": name,
            "file": file,
            "line": line,
        }
        self._put("/log", "foxglove.Log", t_ns, obj)

    def can_frame(self, t_ns: int, msg: Any, channel: str | None = None) -> None:
        """A CAN frame (a python-can Message or anything with its attributes)."""
        ch = str(
            channel if channel is not None else (msg.channel if msg.channel is not None else "can0")
        )
        obj = {
            "channel": ch,
            "arbitration_id": msg.arbitration_id,
            "is_extended_id": bool(msg.is_extended_id),
            "is_remote_frame": bool(msg.is_remote_frame),
            "is_error_frame": bool(msg.is_error_frame),
            "is_fd": bool(msg.is_fd),
            "dlc": msg.dlc,
            "data": bytes(msg.data).hex(),
            "is_rx": bool(msg.is_rx),
        }
        self._put(f"/can/{ch}", "dsnavcon.CanFrame", t_ns, obj)

    def metadata(self, name: str, values: dict[str, Any]) -> None:
        """An extra MCAP metadata record (firmware version once read, target details, ...)."""
        self._w.add_metadata(name, {k: str(v) for k, v in values.items()})

    # ------------------------------------------------------------------ life cycle

    def stream_stats(self) -> list[StreamStats]:
        """Live counters per bus and direction, in the order the streams appeared."""
        return [s.stats for s in self._streams.values()]

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return self._w.message_count

    @property
    def late_messages(self) -> int:
        """Messages handed over later than the reorder window allows: written in order, with
        their log time raised to the latest one written (their publish time is the time given;
        hil/capture/mcap_writer.py)."""
        return self._w.late_messages

    @property
    def chunks_written(self) -> int:
        """Chunks written so far."""
        return self._w.chunks_written

    def flush(self) -> None:
        """Close the open chunk now (a periodic flush bounds what a crash can lose)."""
        self._w.flush()

    def flush_stale(self) -> None:
        """Close the open chunk if it has been open too long (a quiet line still gets saved)."""
        self._w.flush_stale()

    def close(self) -> None:
        """Finish the file (summary, footer) and close it; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        try:
            self._w.finish()
        finally:
            self._file.close()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
