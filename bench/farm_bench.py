"""Load test of the rig farm (hil/farm, docs/farm.md), on loopback only; stops by itself.

    .venv/bin/python bench/farm_bench.py [--rigs 8] [--clients 16] [--observers 10]
                                         [--seconds 10] [--json]

One process serves `--rigs` simulated rigs; this process runs `--clients` client threads,
each locking a free rig (waiting when none is), running a short campaign on it (bring-up, ID
assignment, status and version requests, a speed setpoint, 50 ms of windows) and releasing
it, for `--seconds`; meanwhile `--observers` subscribers watch every rig's telemetry. It
prints:

* the round trip of one 1 ms step through the farm against the same step on a local target
  (p50/p99, idle, then under the load);
* the telemetry messages per second fanned out to the observers, and how many they lost
  (sequence gaps: must be 0);
* the lock hand-over after a holder process is killed (SIGKILL): from the kill to the next
  holder's lock;
* with --fuzz-rigs N (default 4; 0 skips it): a fuzz campaign over the farm (`hil fuzz
  --farm`) on one wall-paced simulated rig (pty-sim: the simulator in real time behind a
  pty), then on N of them, in cases per second (the farm should scale: >= 3.5x on 4 rigs),
  with the findings (each one false: the firmware is correct) and the cases not judged
  because the simulator ran behind the wall clock (`--findings-out` keeps the findings).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hil.farm.client import FarmError, Lock, Watch, ZenohTarget  # noqa: E402
from hil.farm.config import open_session  # noqa: E402
from hil.farm.stepped import SteppedSim  # noqa: E402
from hil.targets.base import NS_PER_MS, StepInputs, StepOutputs, Target  # noqa: E402
from hil.targets.rig import Rig  # noqa: E402


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def serve(n: int, listen: str) -> int:
    """The serving process: n simulated rigs, until SIGTERM."""
    from hil.farm.server import FarmServer

    session = open_session("peer", listen=[listen])
    server = FarmServer(session)
    for i in range(n):
        server.add(f"load-{i + 1}", lambda: SteppedSim(1), log=lambda m: None)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *a: stop.set())
    print(json.dumps({"serving": n}), flush=True)
    stop.wait()
    server.close()
    session.close()
    return 0


def percentiles(xs: list[float]) -> dict[str, float]:
    xs = sorted(xs)
    if not xs:
        return {"p50_ms": float("nan"), "p99_ms": float("nan"), "n": 0}
    return {"p50_ms": round(xs[len(xs) // 2] * 1e3, 3),
            "p99_ms": round(xs[min(len(xs) - 1, int(len(xs) * 0.99))] * 1e3, 3), "n": len(xs)}


def step_latency(target: Target, count: int) -> list[float]:
    """Round trips of `count` empty 1 ms steps on an open target."""
    out = StepOutputs()
    inp = StepInputs()
    lat = []
    for _ in range(count):
        t = time.perf_counter()
        target.step(target.now_ns + NS_PER_MS, inp, out)
        lat.append(time.perf_counter() - t)
        out.clear()
    return lat


def client(session: Any, rigs: list[str], stop: threading.Event, stats: dict[str, Any],
           mu: threading.Lock, idx: int) -> None:
    """Lock a free rig, run a short campaign, release; again until stopped."""
    k = idx
    while not stop.is_set():
        name = rigs[k % len(rigs)]
        k += 1
        target = ZenohTarget(name, session=session, owner=f"client-{idx}")
        try:
            target.open()
        except FarmError:
            time.sleep(0.005)
            continue
        lat: list[float] = []
        try:
            with Rig(target, plant="rino") as rig:
                rig.start(assign_ids="1")
                mc = rig.mcs[0]
                ok = mc.read_status() == 0 and mc.version().startswith("dsPID")
                rig.set_speed(mc, 150)
                inner = target._step

                def timed(until: int, i: StepInputs, o: StepOutputs, inner: Any = inner,
                          lat: list[float] = lat) -> None:
                    t = time.perf_counter()
                    inner(until, i, o)
                    lat.append(time.perf_counter() - t)

                target._step = timed  # type: ignore[method-assign,assignment]
                rig.run_ms(50)
        except FarmError as e:
            with mu:
                stats["errors"].append(str(e))
            continue
        with mu:
            stats["campaigns"] += 1
            stats["campaigns_ok"] += int(ok)
            stats["lat"].extend(lat)


def handover(ep: str, rig: str, session: Any) -> float:
    """Seconds from the SIGKILL of a holder process to the next holder's lock."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("HIL_FARM", "HIL_ZENOH"))}
    p = subprocess.Popen([sys.executable, "-m", "hil.cli", "farm", "lock", "--lease", "120",
                          "--connect", ep, rig], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                         text=True)
    try:
        assert p.stdout is not None
        line = p.stdout.readline()
        if not line:
            raise RuntimeError("the holder process did not lock")
        t0 = time.perf_counter()
        os.kill(p.pid, signal.SIGKILL)
        Lock(session, rig, owner="next").acquire(wait_s=30, poll_s=0.002).release()
        return time.perf_counter() - t0
    finally:
        if p.poll() is None:
            p.kill()
        p.wait(5)


def _finding(f: Any) -> str:
    """A finding's signature and its first failure's detail ('timeout:status: e returned -5,
    want -2'): what tells a pause moved inside a packet from, say, the overload guard."""
    detail = next((str(x.get("detail", "")) for x in f.failures if x.get("detail")), "")
    return f"{f.signature}: {detail}" if detail else str(f.signature)


def fuzz_scaling(rigs: int, cases_per_rig: int, batch: int, seed: int = 1,
                 findings_out: Path | None = None) -> dict[str, Any]:
    """Cases/s of `hil fuzz --farm` on 1 and on `rigs` pty-sim rigs behind one router; with
    `findings_out`, every finding whole (failures, its case and the cases before it) there as
    JSON lines, to tell why a real firmware failed."""
    from hil.fuzz import campaign

    ep = f"tcp/127.0.0.1:{free_port()}"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("HIL_FARM", "HIL_ZENOH"))}
    cmd = [sys.executable, "-m", "hil.cli", "farm"]
    procs = [subprocess.Popen([*cmd, "router", "--listen", ep], cwd=ROOT, env=env,
                              stdout=subprocess.PIPE, text=True)]
    try:
        procs[0].stdout.readline()  # type: ignore[union-attr]
        for i in range(rigs):
            procs.append(subprocess.Popen([*cmd, "serve", "--name", f"wall-{i + 1}", "--target",
                                           "pty-sim", "--connect", ep], cwd=ROOT, env=env,
                                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                          text=True))
        for p in procs[1:]:
            p.stdout.readline()  # type: ignore[union-attr]
        time.sleep(0.5)
        out: dict[str, Any] = {}
        for label, pattern, n in (("one", "wall-1", 1), ("all", "wall-*", rigs)):
            cfg = campaign.Config(cases=cases_per_rig * n, batch=batch, seed=seed, minimise=False,
                                  node_id=ord("9"), farm=pattern, connect=ep)
            res = campaign.run(cfg)
            if findings_out is not None:
                with findings_out.open("a") as fh:
                    for f in res.findings:
                        fh.write(json.dumps({"run": label, "seed": seed, **f.to_json(),
                                             "case": f.case, "history": f.history}) + "\n")
            out[label] = {"rigs": n, "cases": res.cases, "unjudged": len(res.unjudged),
                          "failed": res.failed,
                          "findings": sorted(_finding(f) for f in res.findings),
                          "wall_s": round(res.wall_s, 2),
                          "cases_per_s": round(res.cases / res.wall_s, 2)}
        out["speed_up"] = round(out["all"]["cases_per_s"] / out["one"]["cases_per_s"], 2)
        return out
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rigs", type=int, default=8)
    ap.add_argument("--clients", type=int, default=16)
    ap.add_argument("--observers", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--steps", type=int, default=2000, help="steps of the idle latency test")
    ap.add_argument("--fuzz-rigs", type=int, default=4,
                    help="pty-sim rigs of the fuzz scaling test (0: skip it)")
    ap.add_argument("--fuzz-cases", type=int, default=600, help="fuzz cases per rig")
    ap.add_argument("--fuzz-seed", type=int, default=1, help="the fuzz campaigns' seed")
    ap.add_argument("--fuzz-batch", type=int, default=600,
                    help="cases per shard (each shard starts a fresh real-time simulator: "
                    "small shards measure its start-up more than the farm)")
    ap.add_argument("--findings-out", type=Path, default=None,
                    help="append every fuzz finding, whole, to this file (JSON lines)")
    ap.add_argument("--skip-load", action="store_true", help="only the fuzz scaling test")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--serve", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--listen", default="", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.serve:
        return serve(args.serve, args.listen)

    result: dict[str, Any] = {"rigs": args.rigs, "clients": args.clients,
                              "observers": args.observers, "seconds": args.seconds}
    if not args.skip_load and load_test(args, result):
        return 1
    if args.fuzz_rigs:
        result["fuzz"] = fuzz_scaling(args.fuzz_rigs, args.fuzz_cases, args.fuzz_batch,
                                      args.fuzz_seed, args.findings_out)
    if args.json:
        print(json.dumps(result, indent=1))
        return 0
    if not args.skip_load:
        report(args, result)
    if args.fuzz_rigs:
        f = result["fuzz"]
        print(f"fuzz over the farm, wall-paced pty-sim rigs: 1 rig {f['one']['cases_per_s']} "
              f"cases/s, {f['all']['rigs']} rigs {f['all']['cases_per_s']} cases/s: "
              f"{f['speed_up']}x (target >= 3.5x on 4); findings {f['one']['failed']} / "
              f"{f['all']['failed']} {f['one']['findings'] + f['all']['findings']}; not judged "
              f"(the simulator late) {f['one']['unjudged']} / {f['all']['unjudged']}")
    return 0


def load_test(args: argparse.Namespace, result: dict[str, Any]) -> int:
    """The load test's figures into `result`; 1 if the serving process did not start."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    srv = subprocess.Popen([sys.executable, __file__, "--serve", str(args.rigs), "--listen", ep],
                           stdout=subprocess.PIPE, text=True)
    try:
        assert srv.stdout is not None
        if not srv.stdout.readline():
            print("farm_bench: the serving process did not start", file=sys.stderr)
            return 1
        session = open_session("client", connect=[ep])
        rigs = [f"load-{i + 1}" for i in range(args.rigs)]

        local = SteppedSim(1)
        local.open()
        local_lat = step_latency(local, args.steps)
        local.close()
        remote = ZenohTarget(rigs[0], session=session)
        remote.open()
        remote_lat = step_latency(remote, args.steps)
        remote.close()
        result["idle"] = {"local": percentiles(local_lat), "farm": percentiles(remote_lat)}

        obs_session = open_session("client", connect=[ep])
        watches = [Watch(obs_session, r) for r in rigs for _ in range(args.observers)]
        time.sleep(0.5)  # the subscriptions reach the server
        stats: dict[str, Any] = {"campaigns": 0, "campaigns_ok": 0, "lat": [], "errors": []}
        mu = threading.Lock()
        stop = threading.Event()
        threads = [threading.Thread(target=client, args=(session, rigs, stop, stats, mu, i),
                                    daemon=True) for i in range(args.clients)]
        t0 = time.perf_counter()
        for t in threads:
            t.start()
        time.sleep(args.seconds)
        stop.set()
        for t in threads:
            t.join(30)
        wall = time.perf_counter() - t0
        time.sleep(0.5)  # the last telemetry arrives
        received = sum(w.received for w in watches)
        lost = sum(w.lost for w in watches)
        reordered = sum(s.reordered for w in watches for s in w.stats.values())
        for w in watches:
            w.close()
        obs_session.close()
        result["load"] = {
            "campaigns": stats["campaigns"], "campaigns_ok": stats["campaigns_ok"],
            "campaigns_per_s": round(stats["campaigns"] / wall, 2),
            "step": percentiles(stats["lat"]), "errors": len(stats["errors"]),
            "telemetry_received": received,
            "telemetry_per_s": round(received / wall, 1), "telemetry_lost": lost,
            "telemetry_reordered": reordered,
        }
        result["handover_s"] = round(handover(ep, rigs[0], session), 3)
        session.close()
    finally:
        srv.terminate()
        try:
            srv.wait(10)
        except subprocess.TimeoutExpired:
            srv.kill()
            srv.wait(5)
    return 0


def report(args: argparse.Namespace, result: dict[str, Any]) -> None:
    """The load test's figures, printed."""
    idle, load = result["idle"], result["load"]
    print(f"step round trip, idle: local p50 {idle['local']['p50_ms']} ms p99 "
          f"{idle['local']['p99_ms']} ms; farm p50 {idle['farm']['p50_ms']} ms p99 "
          f"{idle['farm']['p99_ms']} ms (target p99 < 2 ms)")
    print(f"under load ({args.clients} clients, {args.rigs} rigs, {args.observers} observers "
          f"per rig, {args.seconds:g} s): {load['campaigns']} campaigns "
          f"({load['campaigns_ok']} ok, {load['campaigns_per_s']}/s), step p50 "
          f"{load['step']['p50_ms']} ms p99 {load['step']['p99_ms']} ms, "
          f"{load['errors']} error(s)")
    print(f"telemetry: {load['telemetry_received']} messages to the observers "
          f"({load['telemetry_per_s']}/s), {load['telemetry_lost']} lost, "
          f"{load['telemetry_reordered']} reordered")
    print(f"lock hand-over after SIGKILL of the holder: {result['handover_s'] * 1e3:.0f} ms")


if __name__ == "__main__":
    sys.exit(main())
