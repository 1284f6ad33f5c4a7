"""`python -m protocol`: encode packets, decode byte streams, list the catalogue.

Contracts (docs/protocol.md, "Tools"): `encode` prints one packet as lowercase
hex; `decode --json` prints one JSON line per event; bad input is reported on stderr with what,
where and how to fix it, and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Iterable, Iterator
from typing import IO, NoReturn

from . import commands, fields
from .catalog import Field, default
from .commands import Payload
from .decoder import FAULTS, Decoder, ErrorEvent, Event, PacketEvent
from .directions import DIRECTIONS, REPLY, REQUEST
from .fields import PayloadError
from .packet import MAX_DATA, Packet, ProtocolError, byte_repr

EXIT_USAGE = 2
READ_CHUNK = 1 << 20  # raw input is decoded in pieces, so memory stays flat for big captures
FLUSH_LINES = 20000  # timed input: output is written in batches of this many lines


class InputError(Exception):
    """Bad input; the message says what is wrong, where, and how to fix it."""


class _Parser(argparse.ArgumentParser):
    """argparse with exit status 2 and a pointer to --help on every usage error."""

    def error(self, message: str) -> NoReturn:
        """Print the usage error with a pointer to --help and exit 2."""
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n  see `{self.prog} --help`\n")


# ---------------------------------------------------------------------------- input parsing


def parse_hex(text: str, what: str) -> bytes:
    """Bytes from hex digits (whitespace ignored); InputError gives the bad position."""
    digits = []
    for pos, ch in enumerate(text):
        if ch in " \t\r\n":
            continue
        if ch not in "0123456789abcdefABCDEF":
            raise InputError(
                f"{what}: {ch!r} at position {pos} is not a hex digit; "
                "give bytes as pairs of 0-9a-f, e.g. 40315703012cf8"
            )
        digits.append(ch)
    if len(digits) % 2:
        raise InputError(
            f"{what}: odd number of hex digits ({len(digits)}); every byte takes two digits"
        )
    return bytes.fromhex("".join(digits))


def parse_byte(text: str, what: str) -> int:
    """A byte from one character ("1", "W") or 0xNN (for bytes that are not printable)."""
    if len(text) == 1 and ord(text) <= 0xFF:
        return ord(text)
    if text.lower().startswith("0x") and len(text) in (3, 4):
        try:
            return int(text[2:], 16)
        except ValueError:
            pass
    raise InputError(f"{what}: {text!r} is not one character; give e.g. 1 or W, or 0x05 for a byte")


# ---------------------------------------------------------------------------- encode


def _typed_payload(args: argparse.Namespace) -> Payload:
    """The payload of `encode --node`: from --field values or from --data-hex."""
    direction = REPLY if args.reply else REQUEST
    try:
        cmd = commands.command(args.node, args.cmd)
        cls = commands.payload_class(args.node, cmd.cmd, direction)
    except ProtocolError as e:
        raise InputError(f"--cmd {args.cmd}: {e}") from None
    if args.data_hex is not None:
        if args.field:
            raise InputError("give either --data-hex or --field, not both")
        data = parse_hex(args.data_hex, "--data-hex")
        try:
            return cls.from_data(data)
        except PayloadError as e:
            raise InputError(f"--data-hex: {e}") from None
    by_name = {f.name: f for f in cls.FIELDS}
    values: dict[str, object] = {}
    for n, item in enumerate(args.field, 1):
        where = f"--field #{n} {item!r}"
        name, eq, text = item.partition("=")
        if not eq:
            raise InputError(f"{where}: expected NAME=VALUE, e.g. speed=300")
        if name not in by_name:
            listing = ", ".join(by_name) or "none"
            raise InputError(f"{where}: {cls.where()} has no field {name!r}; its fields: {listing}")
        if name in values:
            raise InputError(f"{where}: field {name!r} is given twice")
        try:
            value = fields.parse_text(by_name[name], text, cls.where())
            values[name] = fields.check(by_name[name], value, cls.where(), cls.room())
        except PayloadError as e:
            raise InputError(f"{where}: {e}") from None
    try:
        return cls.from_values(values)
    except PayloadError as e:  # unknown names and bad values were caught above: a field is missing
        raise InputError(f"{e}; add --field NAME=VALUE for each") from None


def cmd_encode(args: argparse.Namespace, out: IO[str]) -> int:
    """`encode`: one packet as hex."""
    pid = parse_byte(args.id, "--id")
    if args.node is not None:
        payload = _typed_payload(args)
        packet = payload.packet(pid)
    else:
        if args.field:
            raise InputError("--field needs --node mc|supervisor (the catalogue names the fields)")
        if args.reply:
            raise InputError("--reply needs --node mc|supervisor")
        data = parse_hex(args.data_hex or "", "--data-hex")
        if len(data) > MAX_DATA:
            raise InputError(
                f"--data-hex: {len(data)} bytes of data; a packet carries at most {MAX_DATA}"
            )
        packet = Packet(pid, parse_byte(args.cmd, "--cmd"), data)
    out.write(packet.encode().hex() + "\n")
    return 0


# ---------------------------------------------------------------------------- decode: input


def _timed_inputs(stream: IO[bytes]) -> Iterator[tuple[int, int, bytes, str | None]]:
    """(line number, t_us, bytes, fault) per line of timed JSON input; InputError on bad lines."""
    prev_t = None
    for lineno, raw in enumerate(stream, 1):
        where = f"line {lineno}"
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise InputError(f"{where}: not UTF-8 text (byte {e.start})") from None
        if not text.strip():
            continue
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as e:
            raise InputError(
                f"{where}: not valid JSON ({e.msg}, column {e.colno}); each line is one object "
                'such as {"t_us": 1500, "hex": "40315703012cf8"}'
            ) from None
        if not isinstance(obj, dict):
            raise InputError(f"{where}: expected a JSON object, got {type(obj).__name__}")
        unknown = sorted(set(obj) - {"t_us", "hex", "fault"})
        if unknown:
            raise InputError(f"{where}: unknown key {unknown[0]!r}; the keys are t_us, hex, fault")
        if "t_us" not in obj:
            raise InputError(f'{where}: "t_us" is missing; every line needs its time in us')
        t = obj["t_us"]
        if isinstance(t, bool) or not isinstance(t, int) or t < 0:
            raise InputError(f'{where}: "t_us" must be a non-negative integer (us), got {t!r}')
        if prev_t is not None and t < prev_t:
            raise InputError(
                f"{where}: t_us {t} is before the previous line's {prev_t}; "
                "times must be non-decreasing"
            )
        prev_t = t
        data = b""
        if "hex" in obj:
            if not isinstance(obj["hex"], str):
                raise InputError(f'{where}: "hex" must be a string of hex digits')
            data = parse_hex(obj["hex"], f'{where}: "hex"')
        fault = obj.get("fault")
        if fault is not None:
            if fault not in FAULTS:
                known = ", ".join(FAULTS)
                raise InputError(f"{where}: unknown fault {fault!r}; faults are {known}")
            if fault == "framing" and len(data) != 1:
                raise InputError(
                    f'{where}: a framing fault carries exactly one byte in "hex" (the byte '
                    f"received with the error), got {len(data)}"
                )
            if fault != "framing" and "hex" in obj:
                raise InputError(
                    f'{where}: a {fault} fault carries no bytes; drop "hex" and send the bytes '
                    "on a line of their own"
                )
        yield lineno, t, data, fault


# ---------------------------------------------------------------------------- decode: output


class _Table:
    """The readable form of events; with a node, packet payloads are decoded by name."""

    def __init__(self, node: str | None, as_node: bool, timed: bool):
        self.node = node
        self.as_node = as_node  # node mode: every packet passed layer 4 as a request
        self.timed = timed

    def header(self) -> str:
        """The column titles."""
        t = f"{'t_us':>10}  " if self.timed else ""
        return f"{'offset':>8}  {t}{'event':<20}  detail"

    def footer(self, start: int) -> str:
        """The note that the input ended inside a packet (no event decides it)."""
        why = "" if self.timed else " (without --timed there are no ticks, so no timeout)"
        return f"end of input inside a packet opened at offset {start}{why}"

    def row(self, e: Event) -> str:
        """One event as a table row."""
        t = f"{'' if e.t_us is None else e.t_us:>10}  " if self.timed else ""
        if isinstance(e, ErrorEvent):
            return f"{e.offset:>8}  {t}{f'error {e.code}':<20}  {e.name}"
        data = e.data.hex() or "-"
        detail = f"id={byte_repr(e.id)} cmd={byte_repr(e.cmd)} data[{len(e.data)}]={data}"
        meaning = self.meaning(e) if self.node is not None else ""
        return f"{e.offset:>8}  {t}{'packet':<20}  {detail}{'  ' + meaning if meaning else ''}"

    def meaning(self, e: PacketEvent) -> str:
        """The payload decoded by name, or why it cannot be."""
        node = self.node
        if node is None:
            return ""
        try:
            c = commands.command(node, e.cmd)
        except PayloadError:
            return f"(no {node} command {byte_repr(e.cmd)})"
        directions = (REQUEST,) if self.as_node else DIRECTIONS
        decoded: list[tuple[str, Payload]] = []
        problems: list[str] = []
        for d in directions:
            if d == REPLY and not c.has_reply:
                continue
            try:
                decoded.append((d, commands.decode_payload(node, c.cmd, e.data, d)))
            except PayloadError as err:
                problems.append(f"{d}: {err.what}")
        if len(decoded) == 1:
            d, p = decoded[0]
            return f"{c.name} {d}: {p.describe() or '(no data)'}"
        if len(decoded) == 2:
            texts = {p.describe() for _, p in decoded}
            if len(texts) == 1:
                return f"{c.name} request or reply: {texts.pop() or '(no data)'}"
            return f"{c.name}: ambiguous (fits both request and reply)"
        return f"{c.name}: does not fit ({'; '.join(problems)})"


class _Output:
    """Collects output lines and writes them joined (one write per batch, not per event)."""

    def __init__(self, out: IO[str], as_json: bool, table: _Table | None):
        self.out = out
        self.as_json = as_json
        self.table = table
        self.lines: list[str] = []
        if table is not None:
            self.lines.append(table.header())

    def add(self, events: Iterable[Event]) -> None:
        """Format events into the pending lines."""
        table = self.table
        if self.as_json or table is None:
            self.lines.extend(e.to_json() for e in events)
        else:
            self.lines.extend(table.row(e) for e in events)

    def flush(self) -> None:
        """Write the pending lines."""
        if self.lines:
            self.out.write("\n".join(self.lines) + "\n")
            self.out.flush()  # a live capture's events should not wait in a pipe buffer
            self.lines = []


def cmd_decode(args: argparse.Namespace, out: IO[str], stdin: IO[bytes]) -> int:
    """`decode`: events of a byte stream (raw, --hex or --timed)."""
    if args.hex is not None and args.timed:
        raise InputError("--timed reads JSON lines from stdin; drop --hex (or drop --timed)")
    if args.id is not None and args.node is None:
        raise InputError("--id needs --node mc|supervisor (the node whose layer 4 to apply)")
    if args.node is not None and args.id is None and args.json:
        raise InputError(
            f"--node {args.node} without --id: add --id C to act as that node (layer 4), or drop "
            "--json to only name the payloads in the table"
        )
    node_id = parse_byte(args.id, "--id") if args.id is not None else None
    data = parse_hex(args.hex, "--hex") if args.hex is not None else None
    as_node = node_id is not None
    dec = Decoder(args.node, node_id) if as_node else Decoder()
    table = None if args.json else _Table(args.node, as_node, args.timed)
    sink = _Output(out, args.json, table)
    try:
        if data is not None:
            sink.add(dec.feed(data))
        elif args.timed:
            pending = 0
            for _, t, chunk, fault in _timed_inputs(stdin):
                if fault is None:
                    events = dec.feed(chunk, t)
                else:
                    events = dec.fault(fault, t, chunk[0] if chunk else None)
                sink.add(events)
                pending += len(events)
                if pending >= FLUSH_LINES:
                    sink.flush()
                    pending = 0
        else:
            # read1 hands over what has arrived, so a live capture piped in is shown as it comes.
            read = getattr(stdin, "read1", stdin.read)
            while chunk := read(READ_CHUNK):
                sink.add(dec.feed(chunk))
                sink.flush()
        if table is not None and dec.open_since is not None:
            sink.lines.append(table.footer(dec.open_since))
    finally:
        sink.flush()  # events decided before an input error are printed first
    return 0


# ---------------------------------------------------------------------------- catalog


def _field_json(f: Field) -> dict[str, object]:
    lo_hi = f.raw_range
    return {
        "name": f.name,
        "type": f.type,
        "size": f.size,
        "unit": f.unit,
        "scale": f.scale,
        "min": lo_hi[0] if lo_hi else None,
        "max": lo_hi[1] if lo_hi else None,
        "allowed": f.allowed,
    }


def catalog_json(node: str | None) -> dict[str, object]:
    """The catalogue (or one node of it) as a JSON-ready dict."""
    cat = default()
    keys = [node] if node else list(cat.nodes)
    return {
        "constants": cat.constants,
        "statuses": [{"code": s.code, "name": s.name, "doc": s.doc} for s in cat.statuses],
        "nodes": {
            k: {
                "title": cat.nodes[k].title,
                "doc": cat.nodes[k].doc,
                "commands": [
                    {
                        "cmd": c.cmd,
                        "name": c.name,
                        "doc": c.doc,
                        "request": [_field_json(f) for f in c.request],
                        "request_length": c.request_length,
                        "reply": [_field_json(f) for f in c.reply] if c.has_reply else None,
                        "reply_length": c.reply_length if c.has_reply else None,
                    }
                    for c in cat.nodes[k].commands
                ],
            }
            for k in keys
        },
    }


def _payload_text(flds: tuple[Field, ...], length: int | None) -> str:
    size = "variable length" if length is None else f"{length} bytes"
    if not flds:
        return "no data"
    return f"{size}: " + ", ".join(f"{f.name} ({fields.describe(f)})" for f in flds)


def catalog_text(node: str | None) -> str:
    """The catalogue (or one node of it) as readable text."""
    cat = default()
    lines = ["constants"]
    width = max(len(k) for k in cat.constants)
    lines += [f"  {k:<{width}}  {v}" for k, v in cat.constants.items()]
    lines += ["", "status codes"]
    lines += [f"  {s.code:>4}  {s.name:<18}  {s.doc}" for s in cat.statuses]
    for key in [node] if node else list(cat.nodes):
        n = cat.nodes[key]
        lines += ["", f"{key}: {n.title}", f"  {n.doc}"]
        for c in n.commands:
            lines.append(f"  {c.cmd}  {c.name:<20}  {c.doc}")
            lines.append(f"       request: {_payload_text(c.request, c.request_length)}")
            if c.has_reply:
                lines.append(f"       reply:   {_payload_text(c.reply, c.reply_length)}")
            else:
                lines.append("       reply:   none")
    return "\n".join(lines) + "\n"


def cmd_catalog(args: argparse.Namespace, out: IO[str]) -> int:
    """`catalog`: commands, fields, status codes and constants."""
    if args.json:
        out.write(json.dumps(catalog_json(args.node), indent=2) + "\n")
    else:
        out.write(catalog_text(args.node))
    return 0


# ---------------------------------------------------------------------------- main


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of `python -m protocol`."""
    nodes = list(default().nodes)
    ap = _Parser(prog="python -m protocol", description="dsNavCon packet protocol tool")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    enc = sub.add_parser("encode", help="print one packet as hex")
    enc.add_argument("--id", required=True, help="ID: one character (1, 0 = broadcast) or 0xNN")
    enc.add_argument("--cmd", required=True, help="command letter (or 0xNN; with --node, a name)")
    enc.add_argument("--data-hex", help="data bytes as hex (raw, or checked against --node)")
    enc.add_argument("--node", choices=nodes, help="encode through this node's catalogue")
    enc.add_argument(
        "--field",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a payload field (repeat for each); ints decimal or 0x.., chars one character, "
        "ascii as text, bytes as hex",
    )
    enc.add_argument("--reply", action="store_true", help="encode the reply payload (with --node)")

    dec = sub.add_parser("decode", help="decode a byte stream into events")
    dec.add_argument("--hex", help="the stream as hex (default: raw bytes on stdin)")
    dec.add_argument(
        "--timed", action="store_true", help='stdin is JSON lines {"t_us": T, "hex": ...}'
    )
    dec.add_argument("--node", choices=nodes, help="act as this node (with --id): adds layer 4")
    dec.add_argument("--id", help="the node's ID (one character or 0xNN)")
    dec.add_argument("--json", action="store_true", help="one JSON line per event (the contract)")

    cat = sub.add_parser("catalog", help="list commands, fields, status codes and constants")
    cat.add_argument("--node", choices=nodes, help="only this node's commands")
    cat.add_argument("--json", action="store_true", help="as one JSON document")
    return ap


def main(
    argv: list[str] | None = None,
    stdout: IO[str] | None = None,
    stdin: IO[bytes] | None = None,
) -> int:
    """Run the tool; returns the exit status (2 for bad input)."""
    ap = build_parser()
    args = ap.parse_args(argv)
    out = stdout if stdout is not None else sys.stdout
    try:
        if args.command == "encode":
            return cmd_encode(args, out)
        if args.command == "decode":
            return cmd_decode(args, out, stdin if stdin is not None else sys.stdin.buffer)
        return cmd_catalog(args, out)
    except (InputError, ProtocolError) as e:
        print(f"{ap.prog} {args.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        # The reader (e.g. `| head`) went away: not an error; keep the exit-time flush quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
