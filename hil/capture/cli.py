"""The capture commands of `hil`: capture, capture repair, tap, decode, stats, view, export.

`add_parser(subparsers)` registers them on the `hil` command's subparsers; every command sets
`func` (args -> exit status). `python -m hil.capture ...` runs them without the `hil` wrapper.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

from hil.capture.packet_fields import DIRECTIONS
from hil.cli_types import positive_int
from hil.file_modes import new_file_mode
from protocol import BAUD
from protocol.directions import REPLY, REQUEST

EXIT_USAGE = 2
EXIT_PORT_GONE = 3  # `hil tap`: the port failed during the run (docs/user-guide.md, "Exit codes")


class _Once(argparse.Action):
    """An option that may be given once: a second value is refused, not silently kept."""

    def __call__(self, parser, namespace, values, option_string=None):
        old = getattr(namespace, self.dest, None)
        if old is not None and old != self.default:
            parser.error(f"argument {option_string}: given twice ({old} and {values}); "
                         "a tap relays one port (run one tap per port)")
        setattr(namespace, self.dest, values)


def _fail(msg: str) -> int:
    print(f"hil: {msg}", file=sys.stderr)
    return EXIT_USAGE


def _input_problem(path: str | Path) -> str | None:
    """Why a recording to read cannot be opened, as a message; None when it can."""
    p = Path(path)
    if not p.exists():
        return f"{p}: no such file; give the path of a recording (.mcap, as hil capture writes)"
    if p.is_dir():
        return f"{p}: is a folder; give the path of a recording (.mcap)"
    return None


def _warn(msg: str) -> None:
    print(f"hil: warning: {msg}", file=sys.stderr)


def _seconds(text: str) -> float:
    """A time in seconds, > 0 (argparse type)."""
    try:
        s = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(s) or s <= 0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: give a time in seconds > 0")
    return s


def _time_offset(text: str) -> float:
    """A time in seconds, >= 0 (argparse type)."""
    try:
        s = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(s) or s < 0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: give a time in seconds >= 0")
    return s


def _output_problem(opt: str, path: str | Path) -> str | None:
    """Why the file `path` (given with option `opt`) cannot be written, or None; checked before
    any work so a missing folder does not cost a whole run."""
    p = Path(path)
    if p.is_dir():
        return f"{opt} {path}: is a folder; give a file name, e.g. {opt} {p / 'out'}{p.suffix}"
    folder = p.parent
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "does not exist"
        return f"{opt} {path}: the folder {folder} {what}; create it first (mkdir -p {folder})"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"{opt} {path}: the folder {folder} is not writable"
    return None


@contextlib.contextmanager
def _replacing(path: str | Path) -> Iterator[str]:
    """A temporary file name next to `path` (with its suffixes, which choose the format) that
    replaces `path` when the block ends without an error; on an error it is removed and
    `path` is left as it was."""
    p = Path(path)
    suffix = "".join(p.suffixes)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name[: len(p.name) - len(suffix)]}.", suffix=suffix,
                               dir=p.parent)
    os.close(fd)
    try:
        yield tmp
        if p.exists():
            with contextlib.suppress(OSError):
                os.chmod(tmp, p.stat().st_mode & 0o7777)
        else:
            os.chmod(tmp, new_file_mode())
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _export_to(path: str | Path, write: Callable[[str], int]) -> int:
    """write(file name) into a temporary file that replaces `path` only when it succeeds."""
    with _replacing(path) as tmp:
        return write(tmp)


def _per_port(values: list[str] | None, n: int, default: list[str], what: str) -> list[str]:
    if not values:
        return default
    if len(values) == 1:
        return values * n
    if len(values) != n:
        raise ValueError(f"give --{what} once (for every port) or once per --port ({n})")
    return values


def _parse_meta(items: list[str] | None) -> dict[str, str]:
    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--meta {item!r}: write KEY=VALUE, e.g. --meta firmware_version=1.0")
        out[key] = value
    return out


# ---------------------------------------------------------------------------- capture


def cmd_capture(args: argparse.Namespace) -> int:
    """Record serial ports and CAN buses until Ctrl-C, SIGTERM, --duration, or every port
    and bus has ended."""
    from hil.can.capture import CanCapture, CanSpec, CanSpecError, Sources
    from hil.capture.live_view import LiveView
    from hil.capture.serial_capture import PortSpec, SerialCapture, record

    ports = args.port or []
    if not ports and not args.can:
        return _fail("capture: give at least one --port URL or --can INTERFACE:CHANNEL "
                     "(or use `hil capture repair`)")
    if not args.output:
        return _fail("capture: give the output file with -o run.mcap")
    n = len(ports)
    if n > 2:
        return _fail("capture: at most two --port (e.g. both directions of one bus)")
    if not ports:
        for opt in ("direction", "bus", "node"):
            if getattr(args, opt):
                return _fail(f"capture: --{opt} is per --port; a CAN bus is recorded as bus "
                             "CHANNEL, its direction read from each frame's identifier")
    from hil.targets import check_port

    try:
        for url in ports:
            check_port(url, f"--port {url}")
        can_specs = [CanSpec.parse(text) for text in args.can or []]
    except ValueError as e:
        return _fail(f"capture: {e}")
    problem = _output_problem("-o", args.output)
    if problem is not None:
        return _fail(f"capture: {problem}")
    try:
        dirs = _per_port(
            args.direction, n, [REPLY] if n == 1 else [REQUEST, REPLY], "direction"
        )[:n]
        buses = _per_port(args.bus, n, ["mc"] * n, "bus")
        nodes = _per_port(args.node, n, ["mc"] * n, "node")
        meta = _parse_meta(args.meta)
    except ValueError as e:
        return _fail(f"capture: {e}")
    if n == 2 and (buses[0], dirs[0]) == (buses[1], dirs[1]):
        return _fail(
            "capture: both ports would record the same bus and direction; "
            "give --direction request --direction reply (or different --bus)"
        )
    clash = sorted(set(buses) & {s.channel for s in can_specs})
    if clash:
        return _fail(f"capture: bus {clash[0]!r} is both a --bus of a port and a --can "
                     "channel; give the port another --bus")
    specs = [PortSpec(u, b, d, nd) for u, b, d, nd in zip(ports, buses, dirs, nodes, strict=True)]
    # Everything opens before the output is touched: a port or bus that does not open
    # leaves it as it was.
    serial_cap = can_cap = None
    try:
        if specs:
            serial_cap = SerialCapture(specs, args.baud, None)
        if can_specs:
            can_cap = CanCapture(can_specs)
    except (OSError, ValueError) as e:  # serial.SerialException is an OSError
        if serial_cap is not None:
            serial_cap.close()
        return _fail(f"capture: {e}")
    parts = [c for c in (serial_cap, can_cap) if c is not None]
    source = parts[0] if len(parts) == 1 else Sources(parts)
    target = "+".join(name for name, c in (("serial", serial_cap), ("can", can_cap)) if c)
    run_meta: dict[str, object] = {"target": target}
    if serial_cap is not None:
        run_meta.update(ports=" ".join(s.url for s in specs), baud=args.baud)
    if can_cap is not None:
        run_meta["can"] = " ".join(s.text for s in can_specs)
    run_meta.update(meta)
    stop = threading.Event()

    def on_signal(signum: int, frame: object) -> None:  # noqa: ARG001 - handler signature
        stop.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        view = None if args.quiet else LiveView(sys.stdout)
        done = record(source, args.output, run_meta, stop=stop, duration_s=args.duration,
                      view=view)
    except (OSError, ValueError, CanSpecError) as e:
        return _fail(f"capture: {e}")
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    errors = (serial_cap.errors if serial_cap else []) + (can_cap.errors if can_cap else [])
    for where, err in errors:
        print(f"hil: capture: {where}: {err}", file=sys.stderr)
    what = []
    if serial_cap is not None:
        what.append(f"{sum(r.bytes for r in serial_cap.readers)} bytes")
    if can_cap is not None:
        what.append(f"{sum(can_cap.frames.values())} CAN frames")
    print(
        f"capture: {', '.join(what)}, {done.messages} messages, {done.chunks} chunks "
        f"in {done.seconds:.1f} s -> {done.path}",
        file=sys.stderr,
    )
    return 0


def cmd_tap(args: argparse.Namespace) -> int:
    """Relay a client on a pty to a port and record both directions (hil/capture/tap.py)."""
    from hil.capture.serial_capture import record
    from hil.capture.tap import REPLY, REQUEST, Tap, link_problem, make_link, remove_link
    from hil.targets import check_port

    try:
        check_port(args.port, f"--port {args.port}")
        meta = _parse_meta(args.meta)
    except ValueError as e:
        return _fail(f"tap: {e}")
    problem = _output_problem("-o", args.output) or (
        None if args.link is None else link_problem(args.link)
    )
    if problem is not None:
        return _fail(f"tap: {problem}")
    stop = threading.Event()

    def on_signal(signum, frame):  # noqa: ARG001 - signal handler signature
        stop.set()

    def note(text: str) -> None:
        print(f"hil: tap: {text}", file=sys.stderr, flush=True)

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        try:
            tap = Tap(args.port, args.baud, bus=args.bus, node=args.node, note=note)
        except (OSError, ValueError) as e:  # serial.SerialException is an OSError
            return _fail(f"tap: --port {args.port} does not open: {e}")
        announce = {"pty": tap.path}
        if args.link is not None:
            try:
                make_link(args.link, tap.path)
            except OSError as e:
                tap.close()
                return _fail(f"tap: --link {args.link}: {e}")
            announce["link"] = str(args.link)
        try:
            print(json.dumps(announce), flush=True)
            meta = {"target": "serial", "ports": args.port, "baud": args.baud,
                    "tap_pty": tap.path, **meta}
            done = record(tap, args.output, meta, stop=stop, duration_s=args.seconds)
        finally:
            if args.link is not None:
                remove_link(args.link, tap.path)
    except (OSError, ValueError) as e:
        return _fail(f"tap: {e}")
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    print(
        f"tap: {tap.bytes[REQUEST]} bytes {REQUEST} (client -> port), {tap.bytes[REPLY]} bytes "
        f"{REPLY} (port -> client), {done.messages} messages, {done.chunks} chunks in "
        f"{done.seconds:.1f} s -> {done.path}",
        file=sys.stderr,
    )
    if tap.undelivered:
        note(f"{tap.undelivered} bytes from the port came while no client had the pty open: "
             "recorded, not delivered")
    if tap.dropped_unread:
        note(f"{tap.dropped_unread} bytes from the port were dropped: the client stopped "
             "reading (recorded, not delivered)")
    if tap.error is not None:
        print(f"hil: tap: --port {args.port} went away: {tap.error}; the recording up to then "
              f"is complete in {done.path}", file=sys.stderr)
        return EXIT_PORT_GONE
    return 0


def cmd_repair(args: argparse.Namespace) -> int:
    """Rewrite a truncated recording as a valid one."""
    from hil.capture.repair import RepairError, repair

    try:
        report = repair(args.input, args.output)
    except (OSError, RepairError) as e:
        return _fail(f"capture repair: {e}")
    print(f"capture repair: {report.summary()}", file=sys.stderr)
    return 0


# ---------------------------------------------------------------------------- reading


def cmd_decode(args: argparse.Namespace) -> int:
    """Print the decoded packet table (or JSON lines)."""
    from hil.capture import reading

    for opt in ("id", "cmd"):
        v = getattr(args, opt)
        if v is not None and len(v) != 1:
            return _fail(
                f"decode: --{opt} takes one character, e.g. --{opt} {'1' if opt == 'id' else 'W'}"
            )
    if args.since is not None and args.until is not None and args.since > args.until:
        return _fail(
            f"decode: --since {args.since:g} is after --until {args.until:g}: no time is in "
            "both; give --since S1 --until S2 with S1 <= S2"
        )
    try:
        rows = reading.rows(
            args.input,
            bus=args.bus,
            node_id=args.id,
            cmd=args.cmd,
            since_s=args.since,
            until_s=args.until,
        )
        t0, _ = reading.time_range(args.input)
    except (OSError, reading.RecordingError) as e:
        return _fail(f"decode: {e}")
    if not rows:
        _no_match_warning(args)
    try:
        with reading.damaged(args.input):  # a decoded field missing: the file is damaged
            text = ("".join(r.to_json() + "\n" for r in rows) if args.json
                    else reading.format_rows(rows, t0) + "\n")
    except reading.RecordingError as e:
        return _fail(f"decode: {e}")
    sys.stdout.write(text)
    return 0


def _no_match_warning(args: argparse.Namespace) -> None:
    """Say on stderr which filter left nothing (decode still exits 0: no match is an answer)."""
    from hil.capture import reading

    seen: set[str] = set()

    def note_bus(c) -> bool:  # collects the buses from the summary; reads no message
        if c.metadata.get("kind") in ("packet", "unparsed", "error"):
            seen.add(c.metadata.get("bus", "?"))
        return False

    try:
        for _ in reading.iter_messages(args.input, note_bus):
            pass
    except (OSError, reading.RecordingError):
        return
    buses = sorted(seen)
    given = [f"--{o} {v:g}" if isinstance(v, float) else f"--{o} {v}"
             for o in ("bus", "id", "cmd", "since", "until")
             if (v := getattr(args, o)) is not None]
    if args.bus is not None and args.bus not in buses:
        _warn(f"decode: no bus {args.bus!r} in {args.input}; its buses: "
              f"{', '.join(buses) or 'none'}")
    elif given:
        _warn(f"decode: no packet of {args.input} matches {' '.join(given)}")
    else:
        _warn(f"decode: {args.input} holds no decoded packets")


def cmd_stats(args: argparse.Namespace) -> int:
    """Print per-stream totals."""
    from hil.capture import reading
    from hil.capture.stream_stats import format_table

    try:
        stats = reading.stats(args.input)
    except (OSError, reading.RecordingError) as e:
        return _fail(f"stats: {e}")
    if args.json:
        print(json.dumps([s.to_dict() for s in stats]))
    else:
        print(format_table(stats) if stats else "no bus traffic in this recording")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    """Write a rerun recording (and optionally a PNG summary)."""
    from hil.capture import reading, run_data

    if args.output is None and args.png is None:
        return _fail("view: give -o run.rrd and/or --png summary.png")
    for opt, path in (("-o", args.output), ("--png", args.png)):
        problem = None if path is None else _output_problem(opt, path)
        if problem is not None:
            return _fail(f"view: {problem}")
    try:
        with reading.damaged(args.input):
            rd = run_data.load(args.input)
            if args.output is not None:
                from hil.capture.rerun_view import write_rrd

                write_rrd(rd, args.output)
            if args.png is not None:
                from hil.capture.summary_plot import write_png

                write_png(rd, args.png, title=f"dsNavCon capture: {Path(args.input).name}")
    except (OSError, reading.RecordingError) as e:
        return _fail(f"view: {e}")
    return 0


def cmd_export_pcap(args: argparse.Namespace) -> int:
    """Write a pcap file for Wireshark."""
    from hil.capture import reading
    from hil.capture.pcap_export import export

    problem = _input_problem(args.input) or _output_problem("-o", args.output)
    if problem is not None:
        return _fail(f"export pcap: {problem}")
    try:
        with reading.damaged(args.input):
            n = _export_to(args.output,
                           lambda tmp: export(args.input, tmp, per=args.per, bus=args.bus))
    except (OSError, reading.RecordingError) as e:
        return _fail(f"export pcap: {e}")
    print(f"export pcap: {n} records -> {args.output}", file=sys.stderr)
    return 0


def cmd_export_can(args: argparse.Namespace) -> int:
    """Write the CAN frames with python-can's writer for the output's suffix."""
    from hil.can.export import export, missing_channel
    from hil.capture import reading

    problem = _input_problem(args.input) or _output_problem("-o", args.output)
    if problem is not None:
        return _fail(f"export can: {problem}")
    try:
        with reading.damaged(args.input):
            missing = missing_channel(args.input, args.channel)
            if missing is not None:
                _warn(f"export can: {missing}")
            n = _export_to(args.output,
                           lambda tmp: export(args.input, tmp, channel=args.channel))
    except (OSError, reading.RecordingError, ValueError) as e:
        return _fail(f"export can: {e}")
    print(f"export can: {n} frames -> {args.output}", file=sys.stderr)
    return 0


# ---------------------------------------------------------------------------- parsers


def add_parser(subparsers) -> None:
    """Register capture, tap, decode, stats, view and export on the `hil` subparsers."""
    cap = subparsers.add_parser(
        "capture",
        help="record serial lines and CAN buses to MCAP (or: capture repair)",
        description="Record one or two serial lines (pyserial URLs) and any CAN buses "
        "(python-can) to an MCAP file, with a live decoded view. Stops on Ctrl-C, SIGTERM, "
        "--duration or when every port and bus has ended. docs/capture.md.",
    )
    cap.add_argument(
        "--port",
        action="append",
        metavar="URL",
        help="/dev/ttyUSB0, socket://127.0.0.1:PORT, loop://",
    )
    cap.add_argument(
        "--can",
        action="append",
        metavar="INTERFACE:CHANNEL",
        help="a CAN bus by python-can interface and channel (socketcan:can0, virtual:vcan0); "
        "repeatable; recorded as bus CHANNEL",
    )
    cap.add_argument("--baud", type=positive_int, default=BAUD, help=f"line rate (default {BAUD})")
    cap.add_argument("-o", "--output", metavar="RUN.mcap")
    cap.add_argument(
        "--direction",
        action="append",
        choices=DIRECTIONS,
        help="per port: what it carries (default: reply for one port; request, reply for two)",
    )
    cap.add_argument("--bus", action="append", help="per port: bus name (default mc)")
    cap.add_argument(
        "--node",
        action="append",
        choices=("mc", "supervisor"),
        help="per port: catalogue (default mc)",
    )
    cap.add_argument("--duration", type=_seconds, metavar="S", help="stop after S seconds (> 0)")
    cap.add_argument(
        "--meta",
        action="append",
        metavar="KEY=VALUE",
        help="metadata (firmware_version, target, ...)",
    )
    cap.add_argument("--quiet", action="store_true", help="no live view")
    cap.set_defaults(func=cmd_capture)
    capsub = cap.add_subparsers(dest="capture_command")
    rep = capsub.add_parser("repair", help="recover a truncated recording")
    rep.add_argument("input", metavar="IN.mcap")
    rep.add_argument("-o", "--output", metavar="OUT.mcap", required=True)
    rep.set_defaults(func=cmd_repair)

    tap = subparsers.add_parser(
        "tap",
        help="sit between a client and a serial port on a pty; record both directions",
        description="Open the port, make a pty for the client (its path is the first stdout "
        'line, {"pty": "/dev/pts/N"}), relay the bytes both ways unchanged and record them '
        "to MCAP (client -> port as request, port -> client as reply). Stops on Ctrl-C, "
        "SIGTERM or --seconds (exit 0), or when the port goes away (exit 3). A client may "
        "close and reopen the pty. docs/capture.md, 'Sniffing a live conversation'.",
    )
    tap.add_argument("--port", required=True, metavar="URL", action=_Once,
                     help="the real port: /dev/ttyUSB0, socket://127.0.0.1:PORT, loop://")
    tap.add_argument("--baud", type=positive_int, default=BAUD,
                     help=f"the real port's line rate (default {BAUD}; the pty has none)")
    tap.add_argument("-o", "--output", metavar="RUN.mcap", required=True)
    tap.add_argument("--link", metavar="PATH",
                     help="also name the pty PATH (a symbolic link, removed at the end; an old "
                     "link is replaced, anything else refused)")
    tap.add_argument("--bus", default="mc", help="bus name (default mc)")
    tap.add_argument("--node", choices=("mc", "supervisor"), default="mc",
                     help="whose catalogue decodes the packets (default mc)")
    tap.add_argument("--seconds", "--duration", dest="seconds", type=_seconds, metavar="S",
                     help="stop after S seconds (> 0)")
    tap.add_argument("--meta", action="append", metavar="KEY=VALUE",
                     help="metadata (firmware_version, target, ...)")
    tap.set_defaults(func=cmd_tap)

    dec = subparsers.add_parser("decode", help="print the decoded packets of a recording")
    dec.add_argument("input", metavar="RUN.mcap")
    dec.add_argument("--bus", help="only this bus")
    dec.add_argument("--id", help="only packets with this ID character")
    dec.add_argument("--cmd", help="only packets with this command letter")
    dec.add_argument(
        "--since", type=_time_offset, metavar="S", help="from S seconds after the first message"
    )
    dec.add_argument(
        "--until", type=_time_offset, metavar="S", help="up to S seconds after the first message"
    )
    dec.add_argument("--json", action="store_true", help="one JSON object per line")
    dec.set_defaults(func=cmd_decode)

    st = subparsers.add_parser(
        "stats", help="bytes, packets, errors and rates per bus and direction"
    )
    st.add_argument("input", metavar="RUN.mcap")
    st.add_argument("--json", action="store_true")
    st.set_defaults(func=cmd_stats)

    vw = subparsers.add_parser("view", help="write a rerun .rrd file and/or a PNG summary")
    vw.add_argument("input", metavar="RUN.mcap")
    vw.add_argument("-o", "--output", metavar="RUN.rrd")
    vw.add_argument("--png", metavar="SUMMARY.png")
    vw.set_defaults(func=cmd_view)

    ex = subparsers.add_parser("export", help="export a recording (pcap for Wireshark, CAN logs)")
    exsub = ex.add_subparsers(dest="export_format", required=True)
    pc = exsub.add_parser("pcap", help="pcap with DLT_USER0 (147) for protocol/dsnavcon.lua")
    pc.add_argument("input", metavar="RUN.mcap")
    pc.add_argument("-o", "--output", metavar="RUN.pcap", required=True)
    pc.add_argument(
        "--per",
        choices=("packet", "chunk"),
        default="packet",
        help="one record per decoded packet or per raw read",
    )
    pc.add_argument("--bus", help="only this bus")
    pc.set_defaults(func=cmd_export_pcap)
    cn = exsub.add_parser("can", help="CAN frames as .asc / .blf (python-can writers)")
    cn.add_argument("input", metavar="RUN.mcap")
    cn.add_argument("-o", "--output", metavar="RUN.blf", required=True)
    cn.add_argument("--channel", help="only this CAN channel")
    cn.set_defaults(func=cmd_export_can)


def main(argv: list[str] | None = None) -> int:
    """Run one capture command (the same as `hil <command> ...`)."""
    ap = argparse.ArgumentParser(prog="hil", description="dsNavCon capture tools")
    sub = ap.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = ap.parse_args(argv)
    return args.func(args)
