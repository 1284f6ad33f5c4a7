"""What an engine run may stop on, evaluated by the engine itself in virtual time.

    session.run_until(t_end, [VarIs(0, "status", "==", -40)], check_ns=1_000_000)

Each condition is looked at when a quantum ends; the run stops at the first multiple of
check_ns after one holds (docs/engine.md, "Windows and conditions").
"""

from __future__ import annotations

from dataclasses import dataclass

from hil.engine import link

OPS = {"==": 0, "!=": 1, "<": 2, "<=": 3, ">": 4, ">=": 5}


@dataclass(frozen=True)
class TxnDone:
    """Transaction `seq` of the supervisor emulator is done (reply, timeout, or sent)."""

    seq: int

    def encode(self) -> bytes:
        """The condition on the link."""
        return link.cond_txn(self.seq)


@dataclass(frozen=True)
class PinState:
    """Output `pin` of node `node` is in `state` ("0", "1", "z", "driven")."""

    node: int
    pin: str
    state: str

    def encode(self) -> bytes:
        """The condition on the link."""
        if self.state not in link.PIN_STATES:
            raise ValueError(f"pin state {self.state!r}: one of {', '.join(link.PIN_STATES)}")
        return link.cond_pin(self.node, self.pin, link.PIN_STATES.index(self.state))


@dataclass(frozen=True)
class PacketSeen:
    """The supervisor emulator framed a packet on the return wire of bus `bus`, with this ID
    and command (None: any)."""

    id: str | int | None = None
    cmd: str | int | None = None
    bus: int = 0

    def encode(self) -> bytes:
        """The condition on the link."""
        def byte(v: str | int | None) -> int:
            return 0 if v is None else (ord(v) if isinstance(v, str) else int(v))

        return link.cond_packet(self.bus, byte(self.id), byte(self.cmd))


@dataclass(frozen=True)
class VarIs:
    """Debug variable `name` of node `node` compares to `value` by `op` (== != < <= > >=)."""

    node: int
    name: str
    op: str
    value: int

    def encode(self) -> bytes:
        """The condition on the link."""
        if self.op not in OPS:
            raise ValueError(f"operator {self.op!r}: one of {' '.join(OPS)}")
        return link.cond_var(self.node, self.name, OPS[self.op], self.value)


Condition = TxnDone | PinState | PacketSeen | VarIs
