"""`hil fuzz`: a fault-injection campaign against the simulator or a real board.

    hil fuzz --target sim --cases 100000 --seed 1 [--faults checksum,overrun] [--json]
    hil fuzz --target /dev/ttyUSB0 --cases 500        (faults needing the UART model skipped)
    hil fuzz --replay fixtures/fuzz/reproducers/x.json   replay a reproducer, print its verdict
    hil fuzz --farm ['bench-*'] --cases 20000 --seed 1    shards over the farm's free rigs

Exit status: 0 all cases passed, 1 findings, 2 usage errors, 3 the simulator was killed from
outside (not a finding), 130 interrupted (SIGINT), 143 terminated (SIGTERM).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hil.cli_types import non_negative_int, positive_int
from hil.fuzz.campaign import (
    Config,
    Terminated,
    default_jobs,
    make_target,
    run,
    sigterm_interrupts,
    summary_table,
)
from hil.fuzz.drivers import RigsExhausted, TargetKilled, TargetUnavailable
from hil.fuzz.fault import REGISTRY, GenContext
from hil.fuzz.reproducer import OUT
from hil.targets import check_target


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register `fuzz` on the `hil` command's subparsers."""
    p = subparsers.add_parser("fuzz", help="fault-injection fuzzing campaign",
                              description=__doc__.split("\n")[0])
    p.add_argument("--target", default="sim",
                   help="sim (default), pty-sim (the simulator in real time behind a pty, "
                   "driven as a board) or a pyserial URL / device")
    p.add_argument("--cases", type=positive_int, default=1000,
                   help="number of cases (default 1000)")
    p.add_argument("--seed", default="0", help="campaign seed (same seed, same cases)")
    p.add_argument("--faults", default="", help="comma-separated fault names (default: all); "
                   f"known: {', '.join(REGISTRY)}")
    p.add_argument("--id", default="1", help="the node's ID (default 1)")
    p.add_argument("--jobs", type=non_negative_int, default=0,
                   help="worker processes (default 0: one per core)")
    p.add_argument("--batch", type=positive_int, default=2000,
                   help="cases per fresh firmware process")
    p.add_argument("--firmware", "--sim", dest="firmware", default=None,
                   help="the sim's firmware: a name (default dspid) or a node object (.so)")
    p.add_argument("--out", type=Path, default=OUT,
                   help=f"output folder: reproducers go to OUT/reproducers (default {OUT})")
    p.add_argument("--save-to", "--reproducers", dest="reproducers", type=Path, default=None,
                   help="write the reproducers here instead (e.g. fixtures/fuzz/reproducers "
                   "to add them to the tracked ones)")
    p.add_argument("--no-minimise", action="store_true", help="do not minimise findings")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--replay", type=Path, default=None, help="replay one reproducer file")
    p.add_argument("--farm", nargs="?", const="*", default="", metavar="PATTERN",
                   help="run the shards (--batch cases each) on every free rig of the farm "
                   "whose name matches PATTERN (default *), merged in order (docs/farm.md)")
    p.add_argument("--connect", default=None,
                   help="--farm: the farm's endpoint(s) (default HIL_ZENOH_CONNECT, else "
                   "tcp/127.0.0.1:7447)")
    p.set_defaults(func=main)
    return p


def _config(args) -> Config:
    seed: int | str = int(args.seed) if args.seed.lstrip("-").isdigit() else args.seed
    cfg = Config(target=args.target, cases=args.cases, seed=seed,
                 faults=[f for f in args.faults.split(",") if f], node_id=ord(args.id),
                 batch=args.batch, jobs=args.jobs or default_jobs(), firmware=args.firmware,
                 minimise=not args.no_minimise, progress=not args.json and sys.stderr.isatty(),
                 farm=args.farm, connect=args.connect)
    cfg.reproducers = args.reproducers if args.reproducers is not None else (
        args.out / "reproducers")
    return cfg


def _replay(args, cfg: Config) -> int:
    from hil.fuzz.reproducer import load, replay

    rep = load(args.replay)
    cfg.node_id = rep.node_id
    target = make_target(cfg)
    ctx = GenContext(rep.node_id, capabilities=target.capabilities)
    out = replay(lambda: make_target(cfg), ctx, rep.cases)
    if out.death is not None:
        print(f"{rep.path.name}: firmware {out.death.kind}: {out.death.detail}")
        return 1
    if out.invalid:
        print(f"{rep.path.name}: cannot be replayed: {out.invalid}")
        return 2
    fails = out.verdict.failures if out.verdict is not None else []
    for f in fails:
        print(f"{rep.path.name}: {f.check}: {f.detail}")
    if not fails:
        print(f"{rep.path.name}: passes on {target.description}")
    return 1 if fails else 0


def main(args) -> int:
    """Run the campaign the arguments describe; SIGINT/SIGTERM stop it (and its workers)."""
    try:
        with sigterm_interrupts():
            return _main(args)
    except TargetKilled as exc:
        print(f"hil fuzz: {exc}; campaign stopped", file=sys.stderr)
        return 3
    except RigsExhausted as exc:
        print(f"hil fuzz: {exc}; campaign stopped, no result", file=sys.stderr)
        return 3
    except TargetUnavailable as exc:
        print(f"hil fuzz: the target could not be opened: {exc}; nothing was tested, no "
              "finding recorded", file=sys.stderr)
        return 3
    except KeyboardInterrupt as exc:
        term = isinstance(exc, Terminated)
        print(f"hil fuzz: {'terminated (SIGTERM)' if term else 'interrupted (SIGINT)'}: "
              "workers and simulators stopped", file=sys.stderr)
        return 143 if term else 130


def _main(args) -> int:
    """The campaign (or the replay) and its report."""
    try:
        if not args.farm:  # before any work: names the bad target or device
            check_target(args.target, ["sim", "pty-sim"])
        cfg = _config(args)
        if args.replay is not None:
            return _replay(args, cfg)
        result = run(cfg)
    except ValueError as exc:
        print(f"hil fuzz: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result.to_json(), indent=1))
    else:
        print(summary_table(result))
    return 1 if result.findings else 0


def standalone(argv: list[str] | None = None) -> int:
    """`python -m hil.fuzz ...` (the same as `hil fuzz ...`)."""
    ap = argparse.ArgumentParser(prog="python -m hil.fuzz")
    sub = ap.add_subparsers(dest="command")
    add_parser(sub)
    args = ap.parse_args(["fuzz", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)
