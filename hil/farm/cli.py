"""`hil farm`: serve rigs over zenoh, list them, lock them, watch them (docs/farm.md).

    hil farm serve --name bench-1 --target sim [--bench FILE] [--listen tcp/127.0.0.1:7447]
    hil farm router [--listen tcp/127.0.0.1:7447]      a zenoh router for a lab
    hil farm ls [--json]                               rigs, state, holder, since when
    hil farm lock [--wait S] bench-1 [-- CMD ...]      hold the lock (while CMD runs)
    hil farm unlock bench-1 [--force]                  give back (or break) a lock
    hil farm watch bench-1 [--streams uart,pins] [--seconds S] [--json] [-o run.mcap]

Clients connect to --connect (default: HIL_ZENOH_CONNECT, else tcp/127.0.0.1:7447), with
HIL_ZENOH_USER / HIL_ZENOH_PASSWORD when the farm asks for them. Exit status: 0 done, 1 the
rig refused (locked by someone else, not found), 2 usage or configuration errors, 130/143
interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hil.cli_types import non_negative_seconds, positive_seconds
from hil.farm import keys
from hil.farm.config import (
    DEFAULT_ENDPOINT,
    FarmConfigError,
    Security,
    connect_endpoints,
    open_session,
)
from hil.targets.base import Target, TargetError
from protocol.directions import SHORT


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register `farm` on the `hil` command's subparsers."""
    p = subparsers.add_parser("farm", help="a rig farm over zenoh: serve, ls, lock, watch",
                              description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="farm_command", required=True, metavar="FARM_COMMAND")

    s = sub.add_parser("serve", help="publish a target as a rig of the farm")
    s.add_argument("--name", required=True, help="the rig's name (e.g. bench-1)")
    s.add_argument("--target", default="sim", help="sim (default), pty-sim, or a pyserial "
                   "URL / device path")
    s.add_argument("--bench", default=None, help="sim: a bench file of nodes only")
    s.add_argument("--mcs", type=int, default=1, help="sim: motor controllers (1..4, default 1)")
    s.add_argument("--firmware", default="dspid", help="sim: the firmware (default dspid)")
    s.add_argument("--timing", choices=("zero", "timed"), default="",
                   help="sim: the vmcu's time mode (default: the engine's, timed; fuzz "
                   "campaigns over the farm need zero)")
    s.add_argument("--listen", action="append", default=None,
                   help=f"endpoint to listen on (repeatable; default {DEFAULT_ENDPOINT}); "
                   "a non-loopback one needs --auth-dictionary or TLS client certificates")
    s.add_argument("--connect", action="append", default=None,
                   help="a router to join (repeatable), e.g. tcp/10.0.0.5:7447")
    _security_options(s, listener=True)
    s.set_defaults(func=_serve)

    r = sub.add_parser("router", help="a zenoh router the lab's rigs and clients meet at")
    r.add_argument("--listen", action="append", default=None,
                   help=f"endpoint (repeatable; default {DEFAULT_ENDPOINT})")
    _security_options(r, listener=True)
    r.set_defaults(func=_router)

    ls = sub.add_parser("ls", help="the rigs served: state, holder, since when")
    _client_options(ls)
    ls.add_argument("--json", action="store_true", help="print JSON")
    ls.set_defaults(func=_ls)

    lk = sub.add_parser("lock", help="hold a rig's lock while this command (or CMD) runs")
    lk.add_argument("rig")
    lk.add_argument("--wait", type=non_negative_seconds, default=0.0,
                    help="seconds to wait while someone else holds it (default 0)")
    lk.add_argument("--owner", default=None, help="who holds it (default user@host:pid)")
    lk.add_argument("--lease", type=positive_seconds, default=3.0,
                    help="lease seconds, > 0 (default 3)")
    lk.add_argument("cmd", nargs=argparse.REMAINDER, metavar="-- CMD",
                    help="run CMD with the lock (HIL_FARM_TOKEN), then release it; the "
                    "options of `lock` go before the rig's name")
    _client_options(lk)
    lk.set_defaults(func=_lock)

    ul = sub.add_parser("unlock", help="release a lock handed down, or break one (--force)")
    ul.add_argument("rig")
    ul.add_argument("--force", action="store_true",
                    help="break the lock whoever holds it (its holder's steps are refused)")
    _client_options(ul)
    ul.set_defaults(func=_unlock)

    w = sub.add_parser("watch", help="print a rig's telemetry; report lost messages")
    w.add_argument("rig")
    w.add_argument("--streams", default=",".join(keys.STREAMS),
                   help=f"comma-separated streams (default {','.join(keys.STREAMS)})")
    w.add_argument("--seconds", type=non_negative_seconds, default=0.0,
                   help="stop after this many seconds (default 0: until Ctrl-C)")
    w.add_argument("--json", action="store_true", help="one JSON line per message")
    w.add_argument("-o", "--out", type=Path, default=None, metavar="RUN.mcap",
                   help="record the telemetry into an MCAP file (the layout of `hil capture`; "
                   "`hil decode`/`hil stats` read it; lost/reordered counts in its metadata "
                   "dsnavcon.farm) instead of printing it")
    _client_options(w)
    w.set_defaults(func=_watch)
    return p


def _security_options(p: argparse.ArgumentParser, *, listener: bool) -> None:
    p.add_argument("--auth-dictionary", type=Path, default=None,
                   help="`user:password` lines: clients must authenticate (zenoh usrpwd), "
                   "and only these users may use the farm's keys (access control)")
    p.add_argument("--user", default=None, help="this process's zenoh user (default "
                   "HIL_ZENOH_USER), when it connects to an authenticating router")
    p.add_argument("--password", default=None, help="its password (default HIL_ZENOH_PASSWORD)")
    p.add_argument("--tls-root-ca", type=Path, default=None, help="TLS: the CA of the clients")
    p.add_argument("--tls-cert", type=Path, default=None, help="TLS: this process's certificate")
    p.add_argument("--tls-key", type=Path, default=None, help="TLS: its private key")


def _client_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--connect", default=None,
                   help=f"endpoint(s), comma-separated (default HIL_ZENOH_CONNECT, else "
                   f"{DEFAULT_ENDPOINT})")


def _security(args: argparse.Namespace) -> Security:
    env = Security.from_env()
    return Security(user=getattr(args, "user", None) or env.user,
                    password=getattr(args, "password", None) or env.password,
                    dictionary=getattr(args, "auth_dictionary", None),
                    tls_root_ca=getattr(args, "tls_root_ca", None),
                    tls_cert=getattr(args, "tls_cert", None),
                    tls_key=getattr(args, "tls_key", None))


def _err(msg: str) -> None:
    print(f"hil farm: {msg}", file=sys.stderr)


def _failed(cmd: str, e: Exception) -> int:
    """Say why `hil farm CMD` failed; its exit status: 1 when the farm refused or did not
    answer (a FarmError, a TargetError), 2 for bad input or configuration (ValueError, of
    which FarmConfigError is one)."""
    _err(f"{cmd}: {e}")
    return 1 if isinstance(e, TargetError) else 2


def make_served_target(spec: str, *, bench: str | None = None, mcs: int = 1,
                       firmware: str = "dspid", timing: str = "") -> Callable[[], Target]:
    """A factory of the target `hil farm serve --target` names (a simulated rig behind the
    step interface for 'sim'); ValueError for one it cannot serve."""
    from hil.targets import check_target, make_target

    if spec.startswith("zenoh:"):
        raise ValueError(f"--target {spec}: a farm rig cannot be served again; serve the "
                         "target itself (sim, pty-sim, a serial URL) where it is attached")
    if spec == "sim":
        from hil.farm.stepped import SteppedSim

        SteppedSim(mcs, firmware=firmware, bench=bench, timing=timing)  # bad ones: refused now
        return lambda: SteppedSim(mcs, firmware=firmware, bench=bench, timing=timing)
    if bench is not None:
        raise ValueError(f"--bench {bench}: a bench file is for --target sim only")
    check_target(spec, ["pty-sim", "serial"])
    return lambda: make_target(spec)


class _Stop:
    """Waits for SIGINT/SIGTERM; remembers which."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.signum = 0
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on)

    def _on(self, signum: int, frame: object) -> None:
        self.signum = signum
        self.event.set()

    @property
    def status(self) -> int:
        return 0 if not self.signum else 128 + self.signum


def _serve(args: argparse.Namespace) -> int:
    from hil.farm.server import FarmServer

    try:
        keys.check_rig_name(args.name)
        make = make_served_target(args.target, bench=args.bench, mcs=args.mcs,
                                  firmware=args.firmware, timing=args.timing)
        listen = args.listen if args.listen is not None else (
            [] if args.connect else [DEFAULT_ENDPOINT])
        session = open_session("peer", listen=listen, connect=args.connect or [],
                               security=_security(args))
    except ValueError as e:
        return _failed("serve", e)
    holder = _served_elsewhere(session, args.name)
    if holder is not None:
        session.close()
        _err(f"serve: a rig named {args.name} is already served on this farm ({holder}): a "
             "name is one rig; give another --name, or stop that server first")
        return 2
    stop = _Stop()
    server = FarmServer(session)
    try:
        rig = server.add(args.name, make)
        print(json.dumps({"serving": args.name, "description": rig.target.description,
                          "listen": listen, "connect": args.connect or [],
                          "pid": os.getpid()}), flush=True)
        stop.event.wait()
    finally:
        server.close()
        session.close()
    return stop.status


def _served_elsewhere(session: Any, name: str, timeout_s: float = 1.0) -> str | None:
    """What serves `name` already on this farm (its description and pid), or None."""
    from hil.farm import wire

    replies = [r for r in session.liveliness().get(keys.alive(name), timeout=timeout_s) if r.ok]
    if not replies:
        return None
    for r in session.get(keys.info(name), timeout=timeout_s):
        if r.ok is not None:
            d = wire.decode(r.ok.payload.to_bytes(), "info")
            if isinstance(d, dict):
                return str(d.get("description") or "a server")
    return "a server that did not describe itself"


def _router(args: argparse.Namespace) -> int:
    listen = args.listen or [DEFAULT_ENDPOINT]
    try:
        session = open_session("router", listen=listen, security=_security(args))
    except FarmConfigError as e:
        return _failed("router", e)
    stop = _Stop()
    print(json.dumps({"router": listen, "pid": os.getpid()}), flush=True)
    stop.event.wait()
    session.close()
    return stop.status


def _client(args: argparse.Namespace) -> Any:
    from hil.farm.client import shared_session

    return shared_session(connect_endpoints(args.connect), _security(args))


def _ls(args: argparse.Namespace) -> int:
    from hil.farm.client import list_rigs

    try:
        rigs = list_rigs(_client(args))
    except FarmConfigError as e:
        return _failed("ls", e)
    if args.json:
        print(json.dumps(rigs, indent=1, default=str))
        return 0
    if not rigs:
        print("no rig is served on this farm (`hil farm serve --name NAME --target sim`)")
        return 0
    rows = [("rig", "state", "holder", "since", "target")]
    for r in rigs:
        h = r.get("holder") or {}
        since = time.strftime("%H:%M:%S", time.localtime(h["since"])) if h else "-"
        state = r.get("state", "?") + ("" if not r.get("open") else ", on")
        rows.append((r["name"], state, h.get("owner", "-"), since, r.get("description", "")))
    w = [max(len(row[i]) for row in rows) for i in range(4)]
    for row in rows:
        print("  ".join(f"{c:<{w[i]}}" for i, c in enumerate(row[:4])) + "  " + row[4])
    return 0


def _lock(args: argparse.Namespace) -> int:
    from hil.farm.client import TOKEN_ENV, FarmError, Lock

    cmd = args.cmd[1:] if args.cmd[:1] == ["--"] else list(args.cmd)
    if cmd and cmd[0].startswith("-"):
        _err(f"lock: {cmd[0]} after the rig's name: give the options of `lock` before it "
             "(hil farm lock --wait 10 bench-1 -- CMD)")
        return 2
    if cmd and shutil.which(cmd[0]) is None:
        _err(f"lock: {cmd[0]}: no such program (not a file that can run, nor on PATH); "
             "nothing was locked")
        return 2
    try:
        keys.check_rig_name(args.rig)
        session = _client(args)
        lock = Lock(session, args.rig, owner=args.owner, lease_s=args.lease)
        lock.acquire(args.wait)
    except (ValueError, FarmError) as e:
        return _failed("lock", e)
    token = f"{args.rig}={lock.token}"
    try:
        if cmd:
            env = dict(os.environ)
            env[TOKEN_ENV] = ",".join(x for x in (env.get(TOKEN_ENV), token) if x)
            return _run_locked(cmd, env, lock, args.rig)
        stop = _Stop()
        print(json.dumps({"locked": args.rig, "owner": lock.owner, TOKEN_ENV: token}),
              flush=True)
        while not stop.event.wait(0.2):
            if lock.lost:
                _err(f"lock: the lock of {args.rig} was lost: {lock.lost}")
                return 1
        return stop.status
    finally:
        lock.release()


# Signals `lock -- CMD` passes on to CMD; it ends when CMD has ended, then releases the lock.
# SIGINT is not among them: Ctrl-C reaches CMD from the terminal by itself (as a shell waits
# for its foreground job, `lock` ignores it meanwhile).
_FORWARDED = (signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT)


def _run_locked(cmd: list[str], env: dict[str, str], lock: Any, rig: str) -> int:
    """Run CMD while the lock is held; CMD's exit status (128 + N when a signal N ended it). A
    lock lost meanwhile ends CMD (SIGTERM): the rig may be someone else's by then."""
    try:
        child = subprocess.Popen(cmd, env=env)
    except OSError as e:
        _err(f"lock: {cmd[0]}: cannot run it: {e.strerror or e}")
        return 126
    old = {sig: signal.signal(sig, lambda signum, _f: child.send_signal(signum))
           for sig in _FORWARDED}
    old[signal.SIGINT] = signal.signal(signal.SIGINT, signal.SIG_IGN)
    lost = False
    try:
        while True:
            try:
                rc = child.wait(0.2)
                break
            except subprocess.TimeoutExpired:
                pass
            if lock.lost and not lost:
                lost = True
                _err(f"lock: the lock of {rig} was lost ({lock.lost}): ending {cmd[0]}")
                child.terminate()
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    if lost:
        return 1
    return rc if rc >= 0 else 128 - rc


def _unlock(args: argparse.Namespace) -> int:
    from hil.farm.client import FarmError, delegated_token, query

    try:
        keys.check_rig_name(args.rig)
        session = _client(args)
        if args.force:
            from hil.farm.client import default_owner

            rep = query(session, keys.lock(args.rig), {"op": "break", "by": default_owner()})
            print(f"{args.rig}: " + (f"lock of {rep['broken']} broken" if rep.get("broken")
                                     else "was not locked"))
            return 0
        token = delegated_token(args.rig)
        if token is None:
            _err(f"unlock: no lock of {args.rig} is handed down here (HIL_FARM_TOKEN); a lock "
                 "goes when its `hil farm lock` ends; --force breaks someone else's")
            return 2
        query(session, keys.lock(args.rig), {"op": "release", "token": token})
        print(f"{args.rig}: released")
        return 0
    except (ValueError, FarmError) as e:
        return _failed("unlock", e)


def _watch(args: argparse.Namespace) -> int:
    from hil.farm.client import Watch

    streams = [s for s in args.streams.split(",") if s]
    if args.out is not None:
        return _record(args, streams)
    try:
        keys.check_rig_name(args.rig)
        session = _client(args)

        def show(stream: str, seq: int, t_ns: int, items: list[Any]) -> None:
            if args.json:
                print(json.dumps({"stream": stream, "seq": seq, "t_ns": t_ns,
                                  "items": items}, default=_jsonable), flush=True)
            else:
                print(f"{t_ns / 1e6:12.3f} ms  {stream:<5} #{seq:<6} {_brief(stream, items)}",
                      flush=True)

        watch = Watch(session, args.rig, streams, on_message=show,
                      on_gap=lambda s, msg: _err(f"watch: {msg}"))
    except ValueError as e:
        return _failed("watch", e)
    stop = _Stop()
    stop.event.wait(args.seconds or None)
    watch.close()
    summary = {s: {"received": st.received, "lost": st.lost, "reordered": st.reordered}
               for s, st in watch.stats.items()}
    print(json.dumps({"watched": args.rig, "streams": summary}), file=sys.stderr)
    return 1 if watch.lost else stop.status


def _record(args: argparse.Namespace, streams: list[str]) -> int:
    """`watch -o FILE`: the telemetry into an MCAP recording until --seconds or a signal."""
    from hil.farm.capture import FarmCapture
    from hil.farm.client import FarmError

    out: Path = args.out
    if out.is_dir() or not out.parent.is_dir():
        _err(f"watch: -o {out}: give a file in an existing folder")
        return 2
    try:
        keys.check_rig_name(args.rig)
        bad = [s for s in streams if s not in keys.STREAMS]
        if bad:
            raise ValueError(f"stream(s) {', '.join(bad)}: the streams are "
                             f"{', '.join(keys.STREAMS)}")
        session = _client(args)
        stop = _Stop()
        cap = FarmCapture(session, args.rig, out, streams=tuple(streams))
    except (ValueError, FarmError) as e:
        return _failed("watch", e)
    except OSError as e:
        _err(f"watch: -o {out}: {e.strerror or e}")
        return 2
    print(json.dumps({"recording": str(out), "rig": args.rig, "streams": streams}), flush=True)
    stop.event.wait(args.seconds or None)
    counts = cap.close()
    lost = sum(c["lost"] for c in counts.values())
    print(json.dumps({"watched": args.rig, "recorded": str(out), "messages": cap.messages,
                      "streams": counts}), file=sys.stderr)
    if lost:
        _err(f"watch: {lost} telemetry message(s) lost; the recording says so in its "
             "metadata (dsnavcon.farm)")
    return 1 if lost else stop.status


def _jsonable(o: object) -> object:
    return o.hex() if isinstance(o, bytes | bytearray) else str(o)


def _brief(stream: str, items: list[Any]) -> str:
    if stream == "uart":
        return " ".join(f"{SHORT[d]}{'' if mc < 0 else mc}:{bytes(b).hex()}"
                        for _t, d, mc, b in items)
    if stream == "pins":
        return " ".join(f"{mc}.{pin}={lvl}" for _t, mc, pin, lvl in items)
    if stream == "pwm":
        return " ".join(f"{mc}:{duty:.3f}" for _t, mc, duty in items)
    return " | ".join(str(n[2]) for n in items)
