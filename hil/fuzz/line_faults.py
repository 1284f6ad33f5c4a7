"""Faults below the receive state machine: line errors at the UART, an overrun of its 4-deep
FIFO, an overflow of the layer-2 queue. They need a target with the UART model (the sim);
a real board cannot be made to produce them on demand."""

from __future__ import annotations

from hil.fuzz.case import BREAK, FRAMING, Action, HoldRx, Send, StallMain
from hil.fuzz.fault import (
    IRQ_HOLD,
    MAIN_STALL,
    MS,
    UART_MODEL,
    US,
    Fault,
    gap,
    register,
    sends,
    valid_traffic,
)
from hil.fuzz.model import CODE, QUEUE_ENTRIES, UART_FIFO, WATCHDOG_NS

# Keep byte completions this far from the edges of a hold-off or stall window.
EDGE_NS = 300 * US


@register
class FramingError(Fault):
    """A byte received with a framing error (or a break: 0x00 with FERR): dropped, -3, the
    packet aborted; the rest of the packet, if it follows, is examined afresh."""

    name = "framing"
    code = CODE["framing"]
    needs = frozenset({UART_MODEL})
    doc = "framing error or break on byte k of a packet, the rest sent or not"

    def inject(self, rng, ctx):
        raw = ctx.factory.request(rng, ctx.target_id(rng))
        k = rng.randrange(len(raw))
        flag = FRAMING if rng.random() < 0.8 else BREAK
        flags = bytearray(len(raw))
        flags[k] = flag
        n = len(raw) if rng.random() < 0.5 else k + 1
        s, t = sends(rng, ctx, raw[:n], 0, bytes(flags[:n]))
        acts: list[Action] = list(s)
        if rng.random() < 0.4:
            s2, _ = valid_traffic(rng, ctx, t + gap(rng, ctx), 1, read_status=False)
            acts += s2
        kind = "break" if flag == BREAK else "framing"
        return acts, f"{kind} on byte {k} of {len(raw)}, {n} sent"


@register
class Overrun(Fault):
    """U1RX held off while 5..16 bytes arrive: the fifth sets OERR, reception stops, and the
    ISR at the end of the hold clears it (the FIFO is flushed): -4, everything held is lost."""

    name = "overrun"
    code = CODE["overrun"]
    needs = frozenset({IRQ_HOLD})
    doc = "U1RX interrupt held off while 5..16 bytes arrive at line rate"

    def inject(self, rng, ctx):
        n = rng.randint(UART_FIFO + 1, 16)
        raw = b"".join(ctx.factory.request(rng, ctx.target_id(rng)) for _ in range(4))[:n]
        t0 = 0
        first = EDGE_NS
        burst = Send(first, raw)
        done = int(first + len(raw) * ctx.line.byte_ns)
        t1 = min(done + EDGE_NS + rng.randrange(0, 2 * MS), WATCHDOG_NS - 1 * MS)
        acts: list[Action] = [HoldRx(t0, t1), burst]
        if rng.random() < 0.5:
            s, _ = valid_traffic(rng, ctx, t1 + EDGE_NS, 1, read_status=False)
            acts += s
        return acts, f"U1RX held {(t1 - t0) / MS:.2f} ms over {n} bytes"


@register
class IrqLatency(Fault):
    """U1RX held off while only 1..4 bytes arrive: they wait in the FIFO and must be taken
    in order when the ISR runs — no error, the packet is accepted."""

    name = "irq_latency"
    code = None
    needs = frozenset({IRQ_HOLD})
    doc = "U1RX interrupt held off over 1..4 bytes of a valid packet (no overrun)"

    def inject(self, rng, ctx):
        raw = ctx.factory.request(rng, ctx.target_id(rng))
        n = rng.randint(1, min(UART_FIFO, len(raw)))
        start = rng.randrange(0, len(raw) - n + 1)
        byte = ctx.line.byte_ns
        # the window opens and closes half a byte away from the stop bits around it; the
        # packet goes back to back, so no gap inside it can time out
        t0 = int(start * byte + byte / 2)
        t1 = int((start + n) * byte + byte / 2)
        return [Send(0, raw), HoldRx(t0, t1)], (
            f"U1RX held over bytes {start}..{start + n - 1} of {len(raw)}")


@register
class QueueOverflow(Fault):
    """The main loop starved while more bytes arrive than the layer-2 queue holds: the ISR
    keeps taking bytes, the queue fills, the rest is lost; when the main loop runs again it
    handles the queued entries, then reports -11."""

    name = "rx_queue_overflow"
    code = CODE["rx_queue_overflow"]
    needs = frozenset({MAIN_STALL})
    doc = "main loop starved while 128..160 bytes arrive (queue holds 127), under the watchdog"

    def inject(self, rng, ctx):
        # the stall ends before dsPID's watchdog would reset it (160 bytes: 27.8 ms + 2.6 ms)
        n = rng.randint(QUEUE_ENTRIES + 1, 160)
        raw = bytearray()
        while len(raw) < n:
            raw += ctx.factory.request(rng, ctx.target_id(rng), rng.choice(
                ctx.factory.without_status_read))
        data = bytes(raw[:n])
        done = int(EDGE_NS + n * ctx.line.byte_ns)
        t1 = done + EDGE_NS + rng.randrange(0, 2 * MS)
        acts: list[Action] = [StallMain(0, t1), Send(EDGE_NS, data)]
        if rng.random() < 0.5:
            s, _ = valid_traffic(rng, ctx, t1 + EDGE_NS, 1, read_status=False)
            acts += s
        return acts, f"main loop starved {t1 / MS:.1f} ms over {n} bytes"


@register
class MainLatency(Fault):
    """The main loop starved while fewer bytes arrive than the queue holds: nothing is lost,
    everything is handled late and in order, replies included."""

    name = "main_latency"
    code = None
    needs = frozenset({MAIN_STALL})
    doc = "main loop starved 6..20 ms over valid traffic that fits the queue"

    def inject(self, rng, ctx):
        s, t = valid_traffic(rng, ctx, EDGE_NS, rng.randint(1, 4))
        length = max(t + EDGE_NS, rng.randrange(6 * MS, 20 * MS))
        return [StallMain(0, length), *s], f"main loop starved {length / MS:.1f} ms"
