"""The fault library's base: a fault knows how to inject itself and what it must cause.

A fault class builds the actions of one case (`inject`, times relative to the case start).
What the firmware must then do is the model's business (hil/fuzz/model.py): the scheduler runs
the model over the actions, appends the status read and the recovery probe, and the oracle
checks the target against the model. The fault itself declares

* `code`: the status it is about (None: it must cause no error at all); a generated case
  whose model run does not latch that code (or latches one for a `None` fault) is a
  generator mistake and is drawn again, so every counted case exercises its fault;
* `needs`: the target capabilities it requires (a real board has no UART model), with the
  reason shown when it is skipped.

Adding a fault: subclass Fault in one of the *_faults.py modules, give it a unique `name`,
decorate it with @register, and write `inject` (docs/fuzzing.md, "Adding a fault").
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from hil.fuzz.case import Action, Send
from hil.fuzz.line import LineTiming
from hil.fuzz.model import Conditions
from hil.fuzz.packets import PacketFactory
from hil.targets.base import ANALOG as ANALOG
from hil.targets.base import IRQ_HOLD as IRQ_HOLD
from hil.targets.base import MAIN_STALL as MAIN_STALL
from hil.targets.base import PINS, UART_FAULTS, VIRTUAL_TIME

MS = 1_000_000
US = 1_000

# Target capabilities a fault may need: the targets' own vocabulary (hil/targets/base.py).
UART_MODEL = UART_FAULTS  # per-byte framing/break flags at the UART
HEARTBEAT = PINS  # the harness drives the 1 ms heartbeat
FINE_TIMING = VIRTUAL_TIME  # byte gaps placed to the microsecond

CAPABILITY_REASON = {
    UART_MODEL: "needs per-byte line errors injected at the UART model",
    IRQ_HOLD: "needs the U1RX interrupt held off (an overrun must arise in the UART)",
    MAIN_STALL: "needs the main loop starved so the layer-2 queue overflows",
    HEARTBEAT: "needs the harness to drive the supervisor's 1 ms heartbeat",
    ANALOG: "needs the harness to drive the current-sense input AN1",
    FINE_TIMING: "needs byte gaps placed to the microsecond",
}

# Gaps inside an open packet stay below this, so no tick phase can time it out (the
# receiver times out 4 to 5 ms after a byte, docs/protocol.md).
SAFE_GAP_NS = 3_400 * US
# Silence that times out an open packet whatever the tick phase.
SURE_TIMEOUT_NS = 5_600 * US


@dataclass
class GenContext:
    """What the generators know about the target and the campaign."""

    node_id: int
    factory: PacketFactory = field(default_factory=PacketFactory)
    line: LineTiming = field(default_factory=LineTiming.from_catalog)
    capabilities: frozenset[str] = frozenset()

    @property
    def conditions(self) -> Conditions:
        """What the model may assume on this target (virtual time, or a wall-clock link)."""
        return Conditions.for_capabilities(self.capabilities)

    @property
    def other_ids(self) -> tuple[int, ...]:
        """Valid IDs that are neither this node's nor broadcast."""
        return tuple(b for b in range(ord("1"), ord("9") + 1) if b != self.node_id)

    def target_id(self, rng: random.Random) -> int:
        """Mostly this node, sometimes broadcast ('0')."""
        return self.node_id if rng.random() < 0.8 else ord("0")


class Fault:
    """One kind of fault (see the module doc)."""

    name: str = ""
    code: int | None = None
    needs: frozenset[str] = frozenset()
    weight: float = 1.0
    doc: str = ""

    def inject(self, rng: random.Random, ctx: GenContext) -> tuple[list[Action], str]:
        """The case's actions (times relative to its start) and a one-line note."""
        raise NotImplementedError

    def accepts(self, codes: list[int]) -> bool:
        """True if the model's latched codes show this fault was exercised."""
        if self.code is None:
            return not codes
        return self.code in codes

    def missing(self, capabilities: frozenset[str]) -> str | None:
        """Why this fault cannot run on a target with these capabilities, or None."""
        for need in sorted(self.needs):
            if need not in capabilities:
                return CAPABILITY_REASON[need]
        return None


REGISTRY: dict[str, Fault] = {}


def register(cls: type[Fault]) -> type[Fault]:
    """Class decorator: add one instance of the fault to the registry."""
    if not cls.name or cls.name in REGISTRY:
        raise ValueError(f"fault class {cls.__name__} needs a unique name")
    REGISTRY[cls.name] = cls()
    return cls


# ---------------------------------------------------------------------- timing helpers


def gap(rng: random.Random, ctx: GenContext) -> int:
    """A pause between bytes of one packet that can never time it out."""
    if FINE_TIMING not in ctx.capabilities:
        return 0
    r = rng.random()
    if r < 0.7:
        return 0
    if r < 0.9:
        return rng.randrange(0, 1 * MS)
    return rng.randrange(1 * MS, SAFE_GAP_NS)


def sends(rng: random.Random, ctx: GenContext, raw: bytes, t: int,
          flags: bytes = b"") -> tuple[list[Send], int]:
    """raw on the wire from t, cut into pieces with safe gaps between them; returns the sends
    and the time the last byte is done."""
    out: list[Send] = []
    byte = ctx.line.byte_ns
    i = 0
    n = len(raw)
    while i < n:
        j = i + 1
        while j < n and rng.random() < 0.75:
            j += 1
        out.append(Send(t, raw[i:j], flags[i:j] if flags else b""))
        t = int(t + (j - i) * byte) + 1 + (gap(rng, ctx) if j < n else 0)
        i = j
    return out, t


def valid_traffic(rng: random.Random, ctx: GenContext, t: int, count: int,
                  read_status: bool = True) -> tuple[list[Send], int]:
    """count well-formed requests (any command, boundary values) for this node or broadcast,
    with safe gaps between and inside them; without `e` unless read_status (a trailer after
    a fault must not clear the status the case is about)."""
    out: list[Send] = []
    commands = ctx.factory.commands if read_status else ctx.factory.without_status_read
    for _ in range(count):
        raw = ctx.factory.request(rng, ctx.target_id(rng), rng.choice(commands))
        s, t = sends(rng, ctx, raw, t)
        out += s
        t += gap(rng, ctx)
    return out, t
