"""Faults in the packets themselves: what layers 3 and 4 must flag, drop or accept."""

from __future__ import annotations

import random

from hil.fuzz.case import Action
from hil.fuzz.fault import (
    MS,
    SURE_TIMEOUT_NS,
    Fault,
    GenContext,
    gap,
    register,
    sends,
    valid_traffic,
)
from hil.fuzz.model import CODE
from protocol.packet import HEADER, MAX_DATA


def _lead_in(rng: random.Random, ctx: GenContext) -> tuple[list[Action], int]:
    """Sometimes a valid packet or two before the fault, so it meets a busy receiver."""
    if rng.random() < 0.3:
        s, t = valid_traffic(rng, ctx, 0, rng.randint(1, 2), read_status=False)
        return list(s), t + gap(rng, ctx)
    return [], 0


def _trailer(rng: random.Random, ctx: GenContext, t: int) -> list[Action]:
    """Sometimes valid traffic after the fault: the receiver must be back in step."""
    if rng.random() < 0.4:
        s, _ = valid_traffic(rng, ctx, t + gap(rng, ctx), rng.randint(1, 2), read_status=False)
        return list(s)
    return []


@register
class ValidTraffic(Fault):
    """No fault: well-formed requests of every command with boundary values and split by
    gaps; every reply must come, the status must stay 0."""

    name = "valid"
    code = None
    doc = "valid requests (every command, boundary values, split by safe gaps)"

    def inject(self, rng, ctx):
        s, _ = valid_traffic(rng, ctx, 0, rng.randint(1, 4))
        return list(s), f"{len(s)} piece(s) of valid traffic"


@register
class CorruptChecksum(Fault):
    """A packet (for any ID: every listener verifies every checksum) with a wrong checksum."""

    name = "checksum"
    code = CODE["checksum"]
    doc = "checksum byte off by a non-zero delta, any ID"

    def inject(self, rng, ctx):
        acts, t = _lead_in(rng, ctx)
        node = rng.choice((ctx.node_id, ctx.node_id, ord("0"), rng.choice(ctx.other_ids),
                           rng.randrange(256)))
        c = rng.choice(ctx.factory.commands)
        delta = rng.choice((1, -1, 0x80, rng.randint(1, 255)))
        raw = ctx.factory.raw(node, ord(c.cmd), ctx.factory.payload(rng, c), checksum_delta=delta)
        s, t = sends(rng, ctx, raw, t)
        return acts + s + _trailer(rng, ctx, t), f"{c.cmd!r} to 0x{node:02x}, checksum {delta:+d}"


@register
class Truncated(Fault):
    """A packet cut short, then silence: the receiver must time out (-2) and recover."""

    name = "timeout"
    code = CODE["timeout"]
    doc = "a packet cut after 1..n-1 bytes, then silence past the 5 ms timeout"

    def inject(self, rng, ctx):
        acts, t = _lead_in(rng, ctx)
        raw = ctx.factory.request(rng, ctx.target_id(rng))
        keep = rng.randint(1, len(raw) - 1)
        s, t = sends(rng, ctx, raw[:keep], t)
        # on a wall-clock link the silence may shrink by the link's jitter on its way
        t += SURE_TIMEOUT_NS + ctx.conditions.link_jitter_ns + rng.randrange(0, 3 * MS)
        return acts + s + _trailer(rng, ctx, t), f"{keep} of {len(raw)} bytes, then silence"


@register
class StrayBytes(Fault):
    """Bytes outside a packet: one -5 each, then the receiver resynchronises on '@'."""

    name = "stray"
    code = CODE["out_of_sequence"]
    doc = "1..8 bytes other than '@' between packets, then a valid packet"

    def inject(self, rng, ctx):
        acts, t = _lead_in(rng, ctx)
        n = rng.randint(1, 8)
        stray = bytes(rng.choice([b for b in range(256) if b != HEADER]) for _ in range(n))
        s, t = sends(rng, ctx, stray, t)
        s2, _ = valid_traffic(rng, ctx, t, 1, read_status=False)
        return acts + s + list(s2), f"{n} stray byte(s) {stray.hex()}"


@register
class UnknownCommand(Fault):
    """A well-formed packet for this node whose letter it does not know: -7."""

    name = "unknown_command"
    code = CODE["unknown_command"]
    doc = "a letter outside the node's catalogue, own ID or broadcast"

    def inject(self, rng, ctx):
        acts, t = _lead_in(rng, ctx)
        raw = ctx.factory.unknown_command(rng, ctx.target_id(rng))
        s, t = sends(rng, ctx, raw, t)
        return acts + s + _trailer(rng, ctx, t), f"letter 0x{raw[2]:02x}"


@register
class BadCmdLen(Fault):
    """CmdLen 0 or above max_rx_buff: -8 at the length byte, the rest is examined afresh."""

    name = "buffer_overflow"
    code = CODE["buffer_overflow"]
    doc = "CmdLen 0 or 65..255, any ID"

    def inject(self, rng, ctx):
        acts, t = _lead_in(rng, ctx)
        n = ctx.factory.bad_cmd_len(rng)
        node = rng.choice((ctx.node_id, ord("0"), rng.choice(ctx.other_ids)))
        cmd = ord(rng.choice(ctx.factory.commands).cmd)
        head = bytes((HEADER, node, cmd, n))
        s, t = sends(rng, ctx, head, t)
        return acts + s + _trailer(rng, ctx, t), f"CmdLen {n}"


@register
class WrongLength(Fault):
    """A known command with the wrong data length: -9 at layer 4."""

    name = "parse_incomplete"
    code = CODE["parse_incomplete"]
    doc = "a known fixed-length command with another data length (+-1, 0, 63)"

    def inject(self, rng, ctx):
        acts, t = _lead_in(rng, ctx)
        raw = ctx.factory.wrong_length(rng, ctx.target_id(rng))
        s, t = sends(rng, ctx, raw, t)
        return acts + s + _trailer(rng, ctx, t), f"{chr(raw[2])!r} with {len(raw) - 5} data bytes"


@register
class OtherId(Fault):
    """Packets for another controller or with an ID byte outside '0'-'9': framed and
    verified, then ignored — no reply, no error, even for a read command."""

    name = "other_id"
    code = None
    doc = "valid packets (reads included) for other IDs and for IDs outside '0'..'9'"

    def inject(self, rng, ctx):
        out: list[Action] = []
        t = 0
        ids = []
        for _ in range(rng.randint(1, 3)):
            if rng.random() < 0.5:
                node = rng.choice(ctx.other_ids)
            else:
                node = rng.choice([b for b in range(256) if not 0x30 <= b <= 0x39])
            ids.append(node)
            raw = ctx.factory.request(rng, node)
            s, t = sends(rng, ctx, raw, t)
            out += s
            t += gap(rng, ctx)
        return out, "IDs " + " ".join(f"0x{b:02x}" for b in ids)


@register
class MutatedStream(Fault):
    """Valid packets with random byte mutations (flip, insert, delete, duplicate): whatever
    the specification says must follow, follows. The model alone is the oracle here."""

    name = "mutated"
    code = None
    doc = "valid traffic with random byte flips, insertions, deletions and duplications"

    def accepts(self, codes: list[int]) -> bool:
        """Any outcome is a valid test of the receiver."""
        return True

    def inject(self, rng, ctx):
        raw = bytearray()
        for _ in range(rng.randint(1, 3)):
            raw += ctx.factory.request(rng, ctx.target_id(rng), rng.choice(
                ctx.factory.without_status_read))
        ops = []
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(raw))
            op = rng.choice(("flip", "set", "insert", "delete", "dup"))
            if op == "flip":
                raw[i] ^= 1 << rng.randrange(8)
            elif op == "set":
                raw[i] = rng.choice((HEADER, 0, 0xFF, MAX_DATA + 1, rng.randrange(256)))
            elif op == "insert":
                raw.insert(i, rng.choice((HEADER, rng.randrange(256))))
            elif op == "delete" and len(raw) > 1:
                del raw[i]
            else:
                j = min(len(raw), i + rng.randint(1, 6))
                raw[i:i] = raw[i:j]
            ops.append(f"{op}@{i}")
        s, t = sends(rng, ctx, bytes(raw), 0)
        # an unfinished packet at the end times out before the status read
        return list(s), " ".join(ops)

