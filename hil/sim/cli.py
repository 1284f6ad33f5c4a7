"""`hil sim FIRMWARE [--realtime] [--pty]`: run a firmware on the virtual dsPIC30F.

    hil sim dspid --realtime --pty    paced to wall time, UART1 on a pty; first stdout line
                                      {"pty": "/dev/pts/N"}, then one JSON line per pin event
    hil sim dspid --realtime          the same without a pty (TX bytes as JSON lines)
    hil sim dspid --seconds 2         as fast as possible, every output as a JSON line

In every mode the board around the MCU is emulated by the engine (docs/engine.md): the 1 ms
heartbeat, the supervisor's TX enable and chip select (raised at 1 ms, as a supervisor that
comes up after its motor controllers) and the plant on the motor output.

    hil sim dsodo --seconds 2         the supervisor on its board: the whole robot
                                      (fixtures/benches/robot.toml), the supervisor's outputs
                                      as JSON lines; no real-time mode yet (docs/dsodo.md)

hil/cli.py calls add_parser(subparsers); the chosen command runs args.func(args).
"""

from __future__ import annotations

import argparse
import json
import os
import select
import signal
import sys
import time

from hil import pins
from hil.engine import link
from hil.engine.bench import Bench, BusSpec, HeartbeatSpec, NodeSpec, PlantSpec, SlaveSpec
from hil.engine.process import SimCrashed, SimError, built_firmwares, node_object
from hil.engine.session import BenchSession
from hil.fixtures import FixtureError
from hil.sim.link import Hang, PinChange, PwmChange, Trap, UartTx

ENABLE_AT_NS = 1_000_000  # the supervisor comes up after the motor controllers


def _virtual_seconds(text: str) -> float:
    """--seconds: a finite number >= 0 (argparse type)."""
    try:
        s = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not 0 <= s < float("inf"):
        raise argparse.ArgumentTypeError(f"{text} is not allowed: give virtual seconds >= 0")
    return s


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the `sim` command on the `hil` parser."""
    p = subparsers.add_parser("sim", help="run a firmware on the virtual dsPIC30F",
                              description=__doc__.splitlines()[0])
    p.add_argument("firmware", help="a built firmware: dspid, probe, ... (build/host/nodes/)")
    p.add_argument("--realtime", action="store_true", help="pace virtual time to wall time")
    p.add_argument("--pty", action="store_true", help="with --realtime: UART1 on a pty")
    p.add_argument("--seconds", type=_virtual_seconds, default=1.0,
                   help="without --realtime: virtual seconds to run (default 1)")
    p.add_argument("--plant", default="rino", help="plant parameters (fixtures/plants/NAME.toml)")
    p.add_argument("--seed", type=int, default=1, help="heartbeat jitter seed (no jitter: unused)")
    p.set_defaults(func=run)
    return p


def board_bench(firmware: str, plant: str = "rino", seed: int = 1) -> Bench:
    """One MCU on the dsPID board with its surroundings emulated."""
    name = "mcu"
    return Bench(
        name=f"{firmware} on an emulated board",
        nodes=(NodeSpec(name, firmware),),
        buses=(BusSpec(slaves=(SlaveSpec(name),)),),
        heartbeat=HeartbeatSpec(nodes=(name,), seed=seed),
        plants=(PlantSpec(name, plant),),
    )


def _json(e: object) -> dict:
    if isinstance(e, UartTx):
        return {"t_ns": e.t_ns, "uart": e.unit, "tx": f"{e.byte:02x}"}
    if isinstance(e, PinChange):
        return {"t_ns": e.t_ns, "pin": e.pin, "value": e.value}
    if isinstance(e, PwmChange):
        return {"t_ns": e.t_ns, "pwm": e.channel, "pdc": e.pdc, "ptper": e.ptper,
                "enabled": e.enabled}
    if isinstance(e, Trap):
        return {"t_ns": e.t_ns, "trap": e.name}
    if isinstance(e, Hang):
        return {"t_ns": e.t_ns, "hang": e.name}
    return {"event": repr(e)}


SUPERVISOR_FIRMWARE = "dsodo"  # its board is the whole robot: it has no bench of its own


def _start(args: argparse.Namespace) -> BenchSession:
    if args.firmware == SUPERVISOR_FIRMWARE:
        return BenchSession.start(Bench.load("robot"))
    session = BenchSession.start(board_bench(args.firmware, args.plant, args.seed))
    node = session.node(0)
    node.set_pin(pins.TXEN, 1, at=ENABLE_AT_NS)
    node.set_pin(pins.CS, 1, at=ENABLE_AT_NS)
    return session


def run(args: argparse.Namespace) -> int:
    """Run the sim as asked; returns the exit status."""
    exe = node_object(args.firmware)
    if not exe.exists():
        known = ", ".join(built_firmwares()) or "none"
        print(f"hil sim: {exe} does not exist: no firmware {args.firmware!r} is built; run "
              f"`make -C firmware` (or set HIL_BUILD); firmwares built there: {known}",
              file=sys.stderr)
        return 2
    if args.pty and not args.realtime:
        print("hil sim: --pty needs --realtime", file=sys.stderr)
        return 2
    if args.realtime and args.firmware == SUPERVISOR_FIRMWARE:
        print("hil sim: --realtime is for a motor-controller board (hil sim dspid --realtime); "
              "the supervisor runs in virtual time with the whole robot: hil sim dsodo "
              "--seconds N, or hil/robot/driver.py (docs/dsodo.md)", file=sys.stderr)
        return 2
    try:
        session = _start(args)
    except (SimError, FixtureError) as e:  # FixtureError: --plant names no plant file
        print(f"hil sim: {e}", file=sys.stderr)
        return 2
    if args.realtime:
        return _realtime(session, args.pty)
    return _as_fast_as_possible(session, args.seconds)


def _as_fast_as_possible(session: BenchSession, seconds: float) -> int:
    node = session.node(0)
    t0 = time.perf_counter()
    status = 0
    try:
        step = 10_000_000
        end = int(seconds * 1e9)
        for e in node.events:
            print(json.dumps(_json(e)))
        while session.now_ns < end:
            out = session.run_until(min(end, session.now_ns + step), keep=False)
            for e in node.events_of(out):
                print(json.dumps(_json(e)))
    except SimCrashed as crash:
        print(str(crash), file=sys.stderr)
        status = crash.status if crash.status > 0 else 1
    finally:
        wall = time.perf_counter() - t0
        session.close()
    print(f"hil sim: {seconds:g} s of virtual time in {wall:.3f} s", file=sys.stderr)
    return status


def _realtime(session: BenchSession, pty: bool) -> int:
    """Hand the engine over to wall time and relay its JSON lines to stdout."""
    eng = session.engine
    eng.exchange(link.realtime(pty), link.SYNC)
    # SIGTERM (e.g. from `timeout`) ends the board too, as SIGINT does: it stops cleanly
    # (status 0) and is never left running.
    def stop(*_: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    assert eng.proc.stdout is not None  # the engine is started with stdout=PIPE
    fd = eng.proc.stdout.fileno()
    pending = bytes(eng._buf)
    eng._buf.clear()
    board_gone = False  # the board's output ended without us stopping it
    try:
        while True:
            if pending:
                sys.stdout.buffer.write(pending)
                sys.stdout.buffer.flush()
                pending = b""
            ready, _, _ = select.select([fd], [], [], 1.0)
            if not ready:
                if eng.proc.poll() is not None:
                    board_gone = True
                    break
                continue
            try:
                pending = os.read(fd, 1 << 16)
            except BlockingIOError:
                continue
            if not pending:
                board_gone = True
                break
    except KeyboardInterrupt:
        pass
    except BrokenPipeError:
        eng.kill()
        return 1
    finally:
        if not board_gone and eng.proc.poll() is None:
            eng.proc.terminate()
    try:
        status = eng.proc.wait(timeout=10)
    except Exception:  # noqa: BLE001 - a board that will not go is killed
        eng.kill()
        return 1
    if board_gone and status != 0:
        # the board's process died under us: say how, instead of a bare exit status
        cause = (f"killed by signal {-status} ({signal.Signals(-status).name})"
                 if status < 0 else f"exited with status {status}")
        tail = eng.stderr_tail().strip()
        print(f"hil sim: the simulator process {cause}" + (f"; its last words: {tail}"
              if tail else ""), file=sys.stderr)
        return 3
    return status
