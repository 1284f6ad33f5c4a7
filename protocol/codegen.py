"""Generate the firmware's C header, the docs tables, the typed payload stub
(protocol/nodes.pyi) and the Wireshark dissector (protocol/dsnavcon.lua) from the catalogue.

    python -m protocol.codegen          # rewrite the generated files
    python -m protocol.codegen --check  # exit 1 if any generated file is stale
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import wireshark
from .catalog import Catalog, Field, default
from .commands import camel
from .fields import python_type

ROOT = Path(__file__).resolve().parent.parent
C_HEADER = ROOT / "firmware" / "common" / "proto_catalog.h"
DOCS = ROOT / "docs" / "protocol.md"
STUB = Path(__file__).with_name("nodes.pyi")
BEGIN = "<!-- BEGIN GENERATED FROM protocol/catalog.toml: do not edit by hand -->"
END = "<!-- END GENERATED -->"

LEN_ANY = -1


def _c_len(n: int | None) -> str:
    return "PROTO_LEN_ANY" if n is None else str(n)


def _c_char(ch: str) -> str:
    return "'\\''" if ch == "'" else ("'\\\\'" if ch == "\\" else f"'{ch}'")


def c_header(cat: Catalog) -> str:
    """The text of firmware/common/proto_catalog.h."""
    k = cat.constants
    out = [
        "/* GENERATED from protocol/catalog.toml by `python -m protocol.codegen`: do not edit. */",
        "#ifndef PROTO_CATALOG_H",
        "#define PROTO_CATALOG_H",
        "",
        f"#define PROTO_CATALOG_VERSION {k['version']}",
        f"#define PROTO_HEADER {_c_char(k['header'])}",
        f"#define PROTO_MAX_RX_BUFF {k['max_rx_buff']}",
        f"#define PROTO_MAX_DATA {k['max_rx_buff'] - 1}",
        f"#define PROTO_MAX_PACKET {k['max_rx_buff'] + 4}",
        f"#define PROTO_RX_TIMEOUT_TICKS {k['rx_timeout_ticks']}",
        f"#define PROTO_TICK_US {k['tick_us']}",
        f"#define PROTO_BROADCAST_ID {_c_char(k['broadcast_id'])}",
        f"#define PROTO_STARTUP_ID {_c_char(k['startup_id'])}",
        f"#define PROTO_SUPERVISOR_ID {_c_char(k['supervisor_id'])}",
        f"#define PROTO_ASSIGNABLE_IDS \"{k['assignable_ids']}\"",
        f"#define PROTO_BAUD {k['baud']}UL",
        f"#define PROTO_XTAL_HZ {k['xtal_hz']}UL",
        f"#define PROTO_FCY_HZ {k['fcy_hz']}UL",
        f"#define PROTO_SUPERVISOR_UART2_OFFSET ({k['supervisor_uart2_offset']})",
        f"#define PROTO_SUPERVISOR_I2C_OFFSET ({k['supervisor_i2c_offset']})",
        f"#define PROTO_SUPERVISOR_I2C_ADDRESS 0x{k['supervisor_i2c_address']:02X}u",
        f"#define PROTO_HEARTBEAT_PERIOD_US {k['heartbeat_period_us']}",
        f"#define PROTO_HEARTBEAT_LOST_MS {k['heartbeat_lost_ms']}",
        f"#define PROTO_MC_CURRENT_LIMIT_MA {k['mc_current_limit_ma']}",
        f"#define PROTO_MC_CURRENT_LIMIT_MS {k['mc_current_limit_ms']}",
        f"#define PROTO_MC_TX_BUFFER_SIZE {k['mc_tx_buffer_size']}u",
        f"#define PROTO_MC_KP_DEFAULT {k['mc_kp_default']}",
        f"#define PROTO_MC_KI_DEFAULT {k['mc_ki_default']}",
        f"#define PROTO_MC_KD_DEFAULT {k['mc_kd_default']}",
        f"#define PROTO_MC_KVEL_DEFAULT {k['mc_kvel_default']}L",
        f"#define PROTO_MC_STATE_ERROR {k['mc_state_error']}u",
        f"#define PROTO_MC_STATE_HB_LOST {k['mc_state_hb_lost']}u",
        f"#define PROTO_MC_STATE_OVERLOAD {k['mc_state_overload']}u",
        f"#define PROTO_MC_STATE_STOPPED {k['mc_state_stopped']}u",
        f"#define PROTO_LEN_ANY ({LEN_ANY})",
        "",
        "/* Status codes (latched in the node's status variable until read with 'e'). */",
    ]
    for s in cat.statuses:
        out.append(f"#define ST_{s.name.upper()} ({s.code})")
    out += [
        "",
        "/* X-macro of every status: X(NAME, code, \"name\") */",
        "#define PROTO_STATUSES(X) \\",
    ]
    out += [f'    X({s.name.upper()}, {s.code}, "{s.name}") \\' for s in cat.statuses]
    out += ["    /* end of PROTO_STATUSES */", ""]
    for key, node in cat.nodes.items():
        pfx = key.upper()
        out.append(f"/* {node.title}: command letters and data lengths (bytes). */")
        for c in node.commands:
            nm = f"{pfx}_{c.name.upper()}"
            out.append(f"#define {nm}_CMD {_c_char(c.cmd)}")
            out.append(f"#define {nm}_REQ_LEN {_c_len(c.request_length)}")
            out.append(f"#define {nm}_REPLY_LEN {_c_len(c.reply_length if c.has_reply else 0)}")
        out += [
            "",
            f"/* X-macro of every {key} command: X(NAME, 'letter', request_len, reply_len) */",
            f"#define {pfx}_COMMANDS(X) \\",
        ]
        for c in node.commands:
            rl = c.reply_length if c.has_reply else 0
            out.append(
                f"    X({c.name.upper()}, {_c_char(c.cmd)}, {_c_len(c.request_length)}, "
                f"{_c_len(rl)}) \\"
            )
        out.append(f"    /* end of {pfx}_COMMANDS */")
        out.append(f"#define {pfx}_COMMAND_COUNT {len(node.commands)}")
        fixed_req = [c.request_length for c in node.commands if c.request_length is not None]
        fixed_rep = [c.reply_length for c in node.commands
                     if c.has_reply and c.reply_length is not None]
        out.append(f"/* The longest fixed-length request and reply data of the {key} (bytes). */")
        out.append(f"#define {pfx}_REQ_LEN_MAX {max(fixed_req, default=0)}")
        out.append(f"#define {pfx}_REPLY_LEN_MAX {max(fixed_rep, default=0)}")
        out.append(f"/* Entries of each layer-2 RX queue of the {key} (rx_queue_size), and the")
        out.append(" * request data its receivers keep (rx_data_size; more is buffer_overflow). */")
        out.append(f"#define PROTO_{pfx}_RX_QUEUE_SIZE {node.rx_queue_size}")
        out.append(f"#define PROTO_{pfx}_RX_DATA_SIZE {node.rx_data_size}")
        out.append("")
    out.append("#endif /* PROTO_CATALOG_H */")
    return "\n".join(out) + "\n"


def _field_row(f: Field) -> str:
    size = "rest" if f.size is None else str(f.size)
    rng = ""
    if f.allowed:
        rng = " ".join(f"`{ch}`" for ch in f.allowed)
    elif f.raw_range is not None:
        lo, hi = f.raw_range
        rng = f"{lo} … {hi}"
    scale = "" if f.scale == 1.0 else f"×{f.scale:g}"
    return f"`{f.name}` {f.type}[{size}]" + (f" {f.unit}" if f.unit else "") + (
        f" {scale}" if scale else ""
    ) + (f" ({rng})" if rng else "")


def _payload(fields: tuple[Field, ...]) -> str:
    return "<br>".join(_field_row(f) for f in fields) if fields else "—"


def _len(n: int | None) -> str:
    return "any" if n is None else str(n)


def docs_tables(cat: Catalog) -> str:
    """Markdown tables of constants, status codes and every node's commands."""
    k = cat.constants
    out = ["## Constants", "", "| name | value |", "|---|---|"]
    for key, val in k.items():
        out.append(f"| `{key}` | `{val}` |")
    out += ["", "## Status codes", "", "| code | name | meaning |", "|---|---|---|"]
    for s in cat.statuses:
        out.append(f"| {s.code} | `{s.name}` | {s.doc} |")
    for node in cat.nodes.values():
        out += [
            "",
            f"## {node.title}",
            "",
            node.doc,
            "",
            f"Layer-2 receive queue (`rx_queue_size`): {node.rx_queue_size} entries per port; "
            f"request data kept (`rx_data_size`): {node.rx_data_size} bytes.",
            "",
            "| Cmd | name | request data | reply data | len req/reply | meaning |",
            "|---|---|---|---|---|---|",
        ]
        for c in node.commands:
            lens = f"{_len(c.request_length)} / {_len(c.reply_length) if c.has_reply else '—'}"
            out.append(
                f"| `{c.cmd}` | `{c.name}` | {_payload(c.request)} | {_payload(c.reply)} "
                f"| {lens} | {c.doc} |"
            )
    return "\n".join(out) + "\n"


def docs_page(cat: Catalog, current: str) -> str:
    """docs/protocol.md with the generated block replaced."""
    if BEGIN not in current or END not in current:
        raise SystemExit(f"{DOCS}: the markers {BEGIN!r} … {END!r} are missing; restore them")
    head, rest = current.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + BEGIN + "\n\n" + docs_tables(cat) + "\n" + END + tail


def _stub_class(name: str, fields: tuple[Field, ...], doc: str) -> list[str]:
    out = ["    @dataclass(frozen=True, repr=False)", f"    class {name}(Payload):"]
    out.append(f"        # {doc}"[:100].rstrip())
    if not fields:
        out.append("        pass")
    for f in fields:
        out.append(f"        {f.name}: {python_type(f).__name__}")
    return out


def payload_stub(cat: Catalog) -> str:
    """The text of protocol/nodes.pyi: every node's payload classes with their fields' types."""
    out = [
        "# GENERATED from protocol/catalog.toml by `python -m protocol.codegen`: do not edit.",
        "# The payload classes protocol/commands.py makes at import, as type checkers see them.",
        "from dataclasses import dataclass",
        "",
        "from .commands import NodeCommands, Payload",
    ]
    for key, node in cat.nodes.items():
        out += ["", f"class _{camel(key)}Commands(NodeCommands):", f'    """{node.title}."""', ""]
        for c in node.commands:
            out += _stub_class(camel(c.name), c.request, f"{c.cmd!r} {c.name} request")
            out.append("")
            if c.has_reply:
                out += _stub_class(camel(c.name) + "Reply", c.reply, f"{c.cmd!r} {c.name} reply")
                out.append("")
        out.pop()
    out += ["", ""]
    out += [f"{key}: _{camel(key)}Commands" for key in cat.nodes]
    out += ["", "__all__ = [" + ", ".join(f'"{k}"' for k in cat.nodes) + "]"]
    return "\n".join(out) + "\n"


def outputs(cat: Catalog) -> dict[Path, str]:
    """Every generated file and the text it must hold."""
    return {
        C_HEADER: c_header(cat),
        DOCS: docs_page(cat, DOCS.read_text(encoding="utf-8")),
        STUB: payload_stub(cat),
        wireshark.LUA_PATH: wireshark.generate(cat),
    }


def main(argv: list[str] | None = None) -> int:
    """Write (or --check) the generated files."""
    ap = argparse.ArgumentParser(prog="python -m protocol.codegen", description=__doc__)
    ap.add_argument("--check", action="store_true", help="fail if a generated file is stale")
    args = ap.parse_args(argv)
    if not (C_HEADER.parent.is_dir() and DOCS.is_file()):
        print(
            f"python -m protocol.codegen: no repository at {ROOT} (it writes "
            "firmware/common/proto_catalog.h and docs/protocol.md there); run it from a "
            "checkout of the rig, not from an installed package",
            file=sys.stderr,
        )
        return 2
    cat = default()
    stale = []
    for path, text in outputs(cat).items():
        old = path.read_text(encoding="utf-8") if path.exists() else None
        if old == text:
            continue
        if args.check:
            stale.append(path)
        else:
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path.relative_to(ROOT)}")
    if stale:
        for p in stale:
            print(
                f"stale: {p.relative_to(ROOT)} differs from protocol/catalog.toml; "
                "run `python -m protocol.codegen`",
                file=sys.stderr,
            )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
