"""Helpers of the farm tests: serving processes on free loopback ports, cleaned up always."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from hil.engine.process import engine_program, node_object

ROOT = Path(__file__).resolve().parent.parent
START_TIMEOUT_S = 20.0

needs_sim = pytest.mark.skipif(
    not (node_object("dspid").exists() and engine_program().exists()),
    reason="the dspid node or the engine is not built (make -C firmware)",
)


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def endpoint() -> str:
    """A fresh loopback endpoint."""
    return f"tcp/127.0.0.1:{free_port()}"


def hil(*args: str) -> list[str]:
    """The command line of `hil ARGS` with this interpreter."""
    return [sys.executable, "-m", "hil.cli", *args]


def child_env(**extra: str) -> dict[str, str]:
    """The environment of a child: no farm variables of the caller, plus `extra`."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("HIL_ZENOH_", "HIL_FARM_"))}
    env.update(extra)
    return env


class Proc:
    """A child process whose first stdout line is JSON; killed at exit of the `with`."""

    def __init__(self, cmd: list[str], env: dict[str, str] | None = None) -> None:
        self.cmd = cmd
        self.p = subprocess.Popen(cmd, cwd=ROOT, env=env or child_env(), text=True,
                                  stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE)
        self.stderr: list[str] = []
        threading.Thread(target=self._drain, daemon=True).start()
        self.first = self._first_line()

    def _drain(self) -> None:
        assert self.p.stderr is not None
        for line in self.p.stderr:
            self.stderr.append(line)

    def _first_line(self) -> dict:
        box: list[str] = []
        t = threading.Thread(target=lambda: box.append(self.p.stdout.readline()), daemon=True)
        t.start()
        t.join(START_TIMEOUT_S)
        if not box or not box[0]:
            self.stop()
            raise AssertionError(f"{self.cmd} did not start: {''.join(self.stderr)[-2000:]}")
        return json.loads(box[0])

    @property
    def pid(self) -> int:
        return self.p.pid

    def stop(self) -> int:
        """SIGTERM, then SIGKILL; the exit status."""
        if self.p.poll() is None:
            self.p.terminate()
            try:
                self.p.wait(5)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait(5)
        return int(self.p.returncode)


@contextmanager
def serving(name: str = "bench-1", *extra: str, env: dict[str, str] | None = None,
            listen: str | None = None) -> Iterator[tuple[Proc, str]]:
    """`hil farm serve --name NAME --target sim ...` on a free port: (process, endpoint)."""
    ep = listen or endpoint()
    proc = Proc(hil("farm", "serve", "--name", name, "--listen", ep, *extra), env=env)
    try:
        yield proc, ep
    finally:
        proc.stop()


def free_rigs(pattern: str, ep: str) -> list[dict]:
    """The free rigs matching pattern on the farm at ep ([] while the router is not up)."""
    from hil.farm import fuzz as farm_fuzz

    try:
        return farm_fuzz.free_rigs(pattern, ep)
    except ValueError:
        return []


@contextmanager
def routed_rigs(names: tuple[str, ...], *serve_args: str,
                timeout_s: float = 10.0) -> Iterator[tuple[str, dict[str, Proc]]]:
    """A router on a free port and one `hil farm serve --name N SERVE_ARGS` per name joined to
    it, waited for until every rig is free: (endpoint, {name: process}); all stopped after."""
    import time

    ep = endpoint()
    procs = [Proc(hil("farm", "router", "--listen", ep))]
    servers: dict[str, Proc] = {}
    try:
        for name in names:
            servers[name] = Proc(hil("farm", "serve", "--name", name, *serve_args,
                                     "--connect", ep))
            procs.append(servers[name])
        found = {r["name"] for r in free_rigs("*", ep)}
        deadline = time.monotonic() + timeout_s
        while not set(names) <= found:
            assert time.monotonic() < deadline, "the rigs did not appear on the router"
            time.sleep(0.1)
            found = {r["name"] for r in free_rigs("*", ep)}
        yield ep, servers
    finally:
        for p in reversed(procs):
            p.stop()


@pytest.fixture
def session(farm):
    """A client session on the module's `farm` fixture's endpoint (import it with `farm`)."""
    from hil.farm.config import open_session

    s = open_session("client", connect=[farm.ep])
    yield s
    s.close()

