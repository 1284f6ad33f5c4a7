"""Generate the Wireshark dissector (protocol/dsnavcon.lua) from the catalogue.

    python -m protocol.wireshark            # rewrite protocol/dsnavcon.lua
    python -m protocol.wireshark --check    # exit 1 if the file is stale

The Lua file holds two dissectors:
  dsnavcon      packet bytes only (one or more packets); the node kind whose command names
                apply is a preference (mc / supervisor), the direction is guessed only when
                the data length fits one meaning;
  dsnavcon_hil  the capture export's records: a pseudo-header (version, kind, direction, node,
                stream offset, bus name) in front of packet bytes; see docs/capture.md. It
                registers itself for the link type `hil export pcap` writes (DLT_USER0), so
                its files decode with no preference; a packet split across two raw-chunk
                records of one stream is reassembled (the offsets say they follow).
Both verify every checksum and flag it with expert info. Nothing here names a command: the
tables are written from protocol/catalog.toml.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from protocol.catalog import Catalog, Field, default
from protocol.directions import REPLY, REQUEST

LUA_PATH = Path(__file__).with_name("dsnavcon.lua")
PSEUDO_HEADER_VERSION = 1
# The pcap link type of `hil export pcap` files: DLT_USER0, which Wireshark reads as its
# encapsulation USER0 (DLT_USER0 + n is USERn).
DLT_USER0 = 147
LINKTYPE = DLT_USER0

_PROTO_FIELD = {
    "int8": "int8",
    "uint8": "uint8",
    "int16": "int16",
    "uint16": "uint16",
    "int32": "int32",
    "uint32": "uint32",
    "char": "string",
    "ascii": "string",
    "bytes": "bytes",
}


def _lua_str(s: str) -> str:
    out = []
    for ch in s:
        o = ord(ch)
        if ch in '\\"':
            out.append("\\" + ch)
        elif 0x20 <= o < 0x7F:
            out.append(ch)
        else:
            out.append(f"\\{o:03d}")
    return '"' + "".join(out) + '"'


def _field_entry(node: str, cmd_name: str, direction: str, f: Field) -> tuple[str, str]:
    """(ProtoField declaration, table entry) for one payload field."""
    abbr = f"dsnavcon.{node}.{cmd_name}.{direction}.{f.name}"
    var = f"F_{node}_{cmd_name}_{direction}_{f.name}"
    label = f.name + (f" [{f.unit}]" if f.unit else "")
    kind = _PROTO_FIELD[f.type]
    if kind in ("string", "bytes"):
        decl = f"local {var} = ProtoField.{kind}({_lua_str(abbr)}, {_lua_str(label)})"
    else:
        decl = f"local {var} = ProtoField.{kind}({_lua_str(abbr)}, {_lua_str(label)}, base.DEC)"
    size = f.size if f.size is not None else "nil"
    signed = "true" if f.type.startswith("int") else "false"
    entry = (
        f"{{f = {var}, name = {_lua_str(f.name)}, type = {_lua_str(f.type)}, size = {size}, "
        f"signed = {signed}, scale = {f.scale!r}, unit = {_lua_str(f.unit)}}}"
    )
    return decl, entry


def generate(cat: Catalog | None = None) -> str:
    """The whole Lua source."""
    cat = cat or default()
    decls: list[str] = []
    node_tables: list[str] = []
    field_vars: list[str] = []
    for ni, (key, node) in enumerate(cat.nodes.items()):
        cmd_rows = []
        for c in node.commands:
            parts = [f"name = {_lua_str(c.name)}"]
            for direction, fields, length in (
                (REQUEST, c.request, c.request_length),
                (REPLY, c.reply, c.reply_length),
            ):
                if direction == REPLY and not c.has_reply:
                    continue
                entries = []
                for f in fields:
                    decl, entry = _field_entry(key, c.name, direction, f)
                    decls.append(decl)
                    field_vars.append(decl.split()[1])
                    entries.append(entry)
                n = "nil" if length is None else str(length)
                parts.append(f"{direction} = {{len = {n}, fields = {{{', '.join(entries)}}}}}")
            cmd_rows.append(f"    [{ord(c.cmd)}] = {{{', '.join(parts)}}},  -- {c.cmd!r}")
        node_tables.append(
            f"NODES[{ni}] = {{key = {_lua_str(key)}, title = {_lua_str(node.title)}, cmds = {{\n"
            + "\n".join(cmd_rows)
            + "\n}}"
        )
    node_names = ", ".join(f"[{i}] = {_lua_str(k)}" for i, k in enumerate(cat.nodes))
    pref_enum = ", ".join(f"{{{i + 1}, {_lua_str(k)}, {i}}}" for i, k in enumerate(cat.nodes))
    status = ", ".join(f"[{s.code}] = {_lua_str(s.name)}" for s in cat.statuses)
    return _TEMPLATE.format(
        linktype=LINKTYPE,
        wtap_user=f"USER{LINKTYPE - DLT_USER0}",
        header=cat.header,
        max_rx_buff=cat.max_rx_buff,
        pseudo_version=PSEUDO_HEADER_VERSION,
        node_names=node_names,
        pref_enum=pref_enum,
        status=status,
        field_decls="\n".join(decls),
        field_list=",\n    ".join(field_vars),
        node_tables="\n\n".join(node_tables),
    )


_TEMPLATE = """\
-- dsNavCon packet protocol dissector for Wireshark.
-- GENERATED by `python -m protocol.wireshark` from protocol/catalog.toml: do not edit by hand.
--
-- Use: tshark -X lua_script:protocol/dsnavcon.lua -r run.pcap
-- (files from `hil export pcap`: dsnavcon_hil registers itself for their link type,
-- DLT {linktype}), or map a DLT to "dsnavcon" for bare packet bytes.

local HEADER = {header}
local MAX_RX_BUFF = {max_rx_buff}
local PSEUDO_VERSION = {pseudo_version}
local NODE_NAMES = {{{node_names}}}
local STATUS = {{{status}}}
local NODES = {{}}

local p = Proto("dsnavcon", "dsNavCon packet protocol")
local ph = Proto("dsnavcon_hil", "dsNavCon HIL capture record")

local f_header = ProtoField.uint8("dsnavcon.header", "Header", base.HEX)
local f_id = ProtoField.string("dsnavcon.id", "ID")
local f_cmd = ProtoField.string("dsnavcon.cmd", "Cmd")
local f_cmd_name = ProtoField.string("dsnavcon.cmd_name", "Command")
local f_node = ProtoField.string("dsnavcon.node", "Node kind")
local f_direction = ProtoField.string("dsnavcon.direction", "Direction")
local f_cmdlen = ProtoField.uint8("dsnavcon.cmdlen", "CmdLen", base.DEC)
local f_data = ProtoField.bytes("dsnavcon.data", "Data")
local f_checksum = ProtoField.uint8("dsnavcon.checksum", "Checksum", base.HEX)
local f_checksum_status = ProtoField.uint8("dsnavcon.checksum.status", "Checksum status", base.DEC,
    {{[0] = "Bad", [1] = "Good"}})
local f_stray = ProtoField.bytes("dsnavcon.stray", "Bytes outside a packet")
local f_continuation = ProtoField.bytes("dsnavcon.continuation",
    "Continuation of a packet begun in an earlier record")
local f_reassembled_in = ProtoField.framenum("dsnavcon.reassembled_from",
    "Packet begun in frame")

local h_version = ProtoField.uint8("dsnavcon_hil.version", "Version", base.DEC)
local h_kind = ProtoField.uint8("dsnavcon_hil.kind", "Record kind", base.DEC,
    {{[0] = "packet", [1] = "raw chunk"}})
local h_direction = ProtoField.uint8("dsnavcon_hil.direction", "Direction", base.DEC,
    {{[0] = "request", [1] = "reply"}})
local h_node = ProtoField.uint8("dsnavcon_hil.node", "Node kind", base.DEC, NODE_NAMES)
local h_offset = ProtoField.uint32("dsnavcon_hil.offset", "Stream offset", base.DEC)
local h_bus = ProtoField.string("dsnavcon_hil.bus", "Bus")

local e_checksum = ProtoExpert.new("dsnavcon.checksum.bad", "Bad checksum",
    expert.group.CHECKSUM, expert.severity.ERROR)
local e_cmdlen = ProtoExpert.new("dsnavcon.cmdlen.bad", "CmdLen 0 or above MAX_RX_BUFF",
    expert.group.MALFORMED, expert.severity.ERROR)
local e_truncated = ProtoExpert.new("dsnavcon.truncated", "Packet continues past the record",
    expert.group.MALFORMED, expert.severity.WARN)
local e_continues = ProtoExpert.new("dsnavcon.continues",
    "Packet continues in the stream's next record (reassembled there)",
    expert.group.REASSEMBLE, expert.severity.NOTE)
local e_stray = ProtoExpert.new("dsnavcon.stray.bytes", "Bytes outside a packet (out of sequence)",
    expert.group.SEQUENCE, expert.severity.WARN)
local e_unknown = ProtoExpert.new("dsnavcon.cmd.unknown", "Command not in this node's catalogue",
    expert.group.UNDECODED, expert.severity.NOTE)
local e_length = ProtoExpert.new("dsnavcon.data.length", "Data length differs from the catalogue",
    expert.group.MALFORMED, expert.severity.WARN)

{field_decls}

p.fields = {{
    f_header, f_id, f_cmd, f_cmd_name, f_node, f_direction, f_cmdlen, f_data, f_checksum,
    f_checksum_status, f_stray, f_continuation, f_reassembled_in,
    {field_list}
}}
p.experts = {{e_checksum, e_cmdlen, e_truncated, e_continues, e_stray, e_unknown, e_length}}
ph.fields = {{h_version, h_kind, h_direction, h_node, h_offset, h_bus}}

p.prefs.node = Pref.enum("Node kind", 0, "Whose command names apply to bare packets",
    {{{pref_enum}}}, false)

{node_tables}

local function char(v)
    if v >= 0x20 and v < 0x7f then return string.char(v) end
    return string.format("\\\\x%02x", v)
end

local function value_text(tvb, pos, size, fd)
    if fd.type == "char" or fd.type == "ascii" then return tvb(pos, size):string() end
    if fd.type == "bytes" then return tostring(tvb(pos, size):bytes()) end
    local v = fd.signed and tvb(pos, size):int() or tvb(pos, size):uint()
    if fd.scale ~= 1.0 then return string.format("%g", v * fd.scale) end
    return tostring(v)
end

-- The layout of a command in a direction; direction nil: the one meaning that fits n bytes.
local function layout(cmd, direction, n)
    if direction ~= nil then return cmd[direction], direction end
    local fits = {{}}
    for _, d in ipairs({{"request", "reply"}}) do
        local l = cmd[d]
        if l ~= nil and (l.len == n or (l.len == nil and n >= 0)) then fits[#fits + 1] = d end
    end
    if #fits == 1 then return cmd[fits[1]], fits[1] end
    return nil, nil
end

local function dissect_fields(tvb, tree, pos, n, l)
    local texts = {{}}
    local fixed = 0
    for _, fd in ipairs(l.fields) do fixed = fixed + (fd.size or 0) end
    for _, fd in ipairs(l.fields) do
        local size = fd.size or (n - fixed)
        if size < 0 then break end
        if size > 0 then
            local item = tree:add(fd.f, tvb(pos, size))
            local text = value_text(tvb, pos, size, fd)
            if fd.scale ~= 1.0 then
                item:append_text(string.format(" (x%g = %s%s)", fd.scale, text,
                    fd.unit ~= "" and (" " .. fd.unit) or ""))
            end
            texts[#texts + 1] = fd.name .. "=" .. text
        end
        pos = pos + size
    end
    return table.concat(texts, " ")
end

-- A packet cut by the end of the buffer: truncated, or (open_ok: a raw chunk, whose stream
-- goes on in a later record) continuing in the stream's next record.
local function cut_packet(tvb, tree, pos, open_ok)
    if open_ok then
        tree:add(p, tvb(pos), "Packet (continues in the next record)")
            :add_proto_expert_info(e_continues)
        return tvb:len(), "continues", true
    end
    tree:add(p, tvb(pos), "Packet (truncated)"):add_proto_expert_info(e_truncated)
    return tvb:len(), "truncated", false
end

-- Dissect one packet at pos; returns the position after it, a summary text and whether the
-- packet is open (cut by the end of the buffer, open_ok given).
local function dissect_packet(tvb, pinfo, tree, pos, node_index, direction, open_ok)
    local len = tvb:len()
    if len - pos < 4 then
        return cut_packet(tvb, tree, pos, open_ok)
    end
    local cmdlen = tvb(pos + 3, 1):uint()
    if cmdlen == 0 or cmdlen > MAX_RX_BUFF then
        local t = tree:add(p, tvb(pos, 4), "Packet (bad CmdLen)")
        t:add(f_header, tvb(pos, 1))
        t:add(f_id, tvb(pos + 1, 1))
        t:add(f_cmd, tvb(pos + 2, 1))
        t:add(f_cmdlen, tvb(pos + 3, 1)):add_proto_expert_info(e_cmdlen)
        return pos + 4, "bad CmdLen"
    end
    local total = 4 + cmdlen
    if pos + total > len then
        return cut_packet(tvb, tree, pos, open_ok)
    end
    local id = tvb(pos + 1, 1):uint()
    local cmd = tvb(pos + 2, 1):uint()
    local n = cmdlen - 1
    local node = NODES[node_index]
    local entry = node and node.cmds[cmd]
    local name = entry and entry.name or "?"
    local t = tree:add(p, tvb(pos, total))
    t:add(f_header, tvb(pos, 1))
    t:add(f_id, tvb(pos + 1, 1))
    t:add(f_cmd, tvb(pos + 2, 1))
    t:add(f_node, node and node.key or "?"):set_generated()
    local ci = t:add(f_cmd_name, name)
    ci:set_generated()
    t:add(f_cmdlen, tvb(pos + 3, 1))
    local fields_text = ""
    local shown_dir = direction
    if n > 0 then
        local di = t:add(f_data, tvb(pos + 4, n))
        if entry == nil then
            ci:add_proto_expert_info(e_unknown)
        else
            local l, d = layout(entry, direction, n)
            shown_dir = d
            if l ~= nil then
                if l.len ~= nil and l.len ~= n then
                    di:add_proto_expert_info(e_length)
                else
                    fields_text = dissect_fields(tvb, di, pos + 4, n, l)
                end
            end
        end
    elseif entry == nil then
        ci:add_proto_expert_info(e_unknown)
    end
    if shown_dir ~= nil then t:add(f_direction, shown_dir):set_generated() end
    local sum = 0
    for i = pos, pos + total - 2 do sum = (sum + tvb(i, 1):uint()) % 256 end
    local got = tvb(pos + total - 1, 1):uint()
    local cs = t:add(f_checksum, tvb(pos + total - 1, 1))
    if got == sum then
        cs:append_text(" [correct]")
        t:add(f_checksum_status, 1):set_generated()
    else
        cs:append_text(string.format(" [incorrect, should be 0x%02x]", sum))
        t:add(f_checksum_status, 0):set_generated()
        cs:add_proto_expert_info(e_checksum,
            string.format("Bad checksum 0x%02x, should be 0x%02x", got, sum))
    end
    local summary = string.format("%s %s %s%s", char(id), char(cmd), name,
        fields_text ~= "" and (" " .. fields_text) or "")
    if got ~= sum then summary = summary .. " [BAD CHECKSUM]" end
    t:append_text(", " .. summary)
    return pos + total, summary, false
end

-- Packets and stray bytes of a buffer from pos, as the receiver would frame them; adds a
-- summary per item to infos; returns the position of a packet left open (open_ok), or nil.
local function dissect_stream(tvb, pinfo, tree, pos, node_index, direction, open_ok, infos)
    local len = tvb:len()
    while pos < len do
        if tvb(pos, 1):uint() ~= HEADER then
            local s = pos
            while pos < len and tvb(pos, 1):uint() ~= HEADER do pos = pos + 1 end
            tree:add(f_stray, tvb(s, pos - s)):add_proto_expert_info(e_stray)
            infos[#infos + 1] = string.format("%d stray", pos - s)
        else
            local start, summary, open = pos, nil, false
            pos, summary, open = dissect_packet(tvb, pinfo, tree, pos, node_index, direction,
                open_ok)
            infos[#infos + 1] = summary
            if open then return start end
        end
    end
    return nil
end

local function set_columns(pinfo, infos)
    pinfo.cols.protocol = "DSNAVCON"
    pinfo.cols.info = table.concat(infos, "; ")
end

function p.dissector(tvb, pinfo, tree)
    local infos = {{}}
    dissect_stream(tvb, pinfo, tree, 0, p.prefs.node, nil, false, infos)
    set_columns(pinfo, infos)
    return tvb:len()
end

-- Raw chunks: a packet the receiver got in two (or more) reads is cut by the end of one record
-- and goes on at the start of the stream's next one. On the first pass, in frame order, each
-- stream remembers the bytes of a packet left open and where its next record must start;
-- a record starting there gets them (kept per frame, so later passes show the same).
local streams = {{}}  -- "bus/direction" -> {{next_offset, open (ByteArray), from (frame)}}
local carried = {{}}  -- frame number -> {{bytes (ByteArray), from (frame)}}

function ph.init()
    streams = {{}}
    carried = {{}}
end

local function dissect_chunk(tvb, pinfo, tree, node_index, direction, key, offset)
    local n = tvb:len()
    if not pinfo.visited then
        local st = streams[key]
        if st ~= nil and st.open ~= nil and st.next_offset == offset then
            carried[pinfo.number] = {{bytes = st.open, from = st.from}}
        end
    end
    local infos = {{}}
    local pos = 0
    local open, from = nil, nil
    local c = carried[pinfo.number]
    if c ~= nil then
        local head = c.bytes:len()
        local whole = c.bytes .. tvb:bytes()
        local wtvb = whole:tvb("Reassembled dsNavCon packet")
        local e, summary, still_open = dissect_packet(wtvb, pinfo, tree, 0, node_index,
            direction, true)
        local used = math.min(e - head, n)
        local ci = tree:add(f_continuation, tvb(0, used))
        ci:add(f_reassembled_in, c.from):set_generated()
        if still_open then
            open, from = whole, c.from
            infos[#infos + 1] = "continuation"
        else
            infos[#infos + 1] = summary .. " (reassembled)"
        end
        pos = used
    end
    if pos < n then
        local at = dissect_stream(tvb, pinfo, tree, pos, node_index, direction, true, infos)
        if at ~= nil then open, from = tvb(at):bytes(), pinfo.number end
    end
    if not pinfo.visited then
        streams[key] = {{next_offset = offset + n, open = open, from = from}}
    end
    set_columns(pinfo, infos)
end

function ph.dissector(tvb, pinfo, tree)
    if tvb:len() < 9 or tvb(0, 1):uint() ~= PSEUDO_VERSION then return 0 end
    local blen = tvb(8, 1):uint()
    local hlen = 9 + blen
    if tvb:len() < hlen then return 0 end
    local t = tree:add(ph, tvb(0, hlen))
    t:add(h_version, tvb(0, 1))
    t:add(h_kind, tvb(1, 1))
    t:add(h_direction, tvb(2, 1))
    t:add(h_node, tvb(3, 1))
    t:add(h_offset, tvb(4, 4))
    t:add(h_bus, tvb(9, blen))
    local direction = tvb(2, 1):uint() == 0 and "request" or "reply"
    local node_index = tvb(3, 1):uint()
    local bus = tvb(9, blen):string()
    t:append_text(string.format(", %s/%s (%s)", bus, direction, NODE_NAMES[node_index] or "?"))
    if tvb:len() > hlen then
        local body = tvb(hlen):tvb()
        if tvb(1, 1):uint() == 1 then
            dissect_chunk(body, pinfo, tree, node_index, direction, bus .. "/" .. direction,
                tvb(4, 4):uint())
        else
            local infos = {{}}
            dissect_stream(body, pinfo, tree, 0, node_index, direction, false, infos)
            set_columns(pinfo, infos)
        end
    end
    return tvb:len()
end

-- The link type of `hil export pcap` files (DLT {linktype}): decoded with no preference. (A
-- DLT_USER table entry mapping it to dsnavcon_hil, as older instructions said, does the same.)
DissectorTable.get("wtap_encap"):add((wtap_encaps or wtap).{wtap_user}, ph)
"""


def main(argv: list[str] | None = None) -> int:
    """Write or check protocol/dsnavcon.lua."""
    ap = argparse.ArgumentParser(
        prog="python -m protocol.wireshark", description=__doc__.split("\n")[0]
    )
    ap.add_argument("--check", action="store_true", help="exit 1 if the Lua file is stale")
    ap.add_argument("-o", "--output", type=Path, default=LUA_PATH)
    args = ap.parse_args(argv)
    text = generate()
    if args.check:
        current = args.output.read_text(encoding="utf-8") if args.output.exists() else ""
        if current != text:
            print(
                f"{args.output} is stale: run `python -m protocol.wireshark` to regenerate it",
                file=sys.stderr,
            )
            return 1
        return 0
    args.output.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
