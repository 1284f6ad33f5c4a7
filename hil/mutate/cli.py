"""`hil mutate`: the firmware's mutation score under a pytest selection (docs/mutation.md).

    hil mutate --firmware dspid --tests "tests/test_dspid_safety.py tests/test_closed_loop.py"
               --jobs 2 --limit 20 --seed 1 --out out/mutate [--min-score 0.6]
    hil mutate --firmware dspid --list [--operators flip-comparison,off-by-one]
               [--files 'dspid/speed.*'] [--limit 20 --seed 1]
    hil mutate --firmware dspid --tests tests/test_dspid_safety.py --mutant ID   # one again

Exit status: 0 done (the score is a figure, not a verdict), 1 the score is below --min-score,
2 bad input (unknown firmware or operator, a test path that does not exist, nothing to mutate,
a selection that fails on the unmutated firmware, a bad equivalents file), 3 the unmutated
firmware does not build, 130 / 143 interrupted by SIGINT / SIGTERM (no report).
"""

from __future__ import annotations

import argparse
import shlex
import shutil
import sys
import tempfile
import time
from pathlib import Path

from hil import locations
from hil.cli_types import non_negative_int, out_folder_problem, positive_int, positive_seconds
from hil.mutate import build, equivalents, report, run, sites
from hil.mutate.operators import OPERATORS
from hil.schemas import nearest

OUT = Path("out/mutate")


def _operator_list(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    for n in names:
        if n not in OPERATORS:
            raise argparse.ArgumentTypeError(
                f"unknown operator {n!r}{nearest(n, list(OPERATORS))}; the operators are "
                f"{', '.join(OPERATORS)}")
    if not names:
        raise argparse.ArgumentTypeError("give operator names, comma-separated")
    return names


def _fraction(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 <= x <= 1.0:
        raise argparse.ArgumentTypeError(f"{x} is not allowed: give a score from 0 to 1")
    return x


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register `mutate` on the `hil` command's subparsers."""
    p = subparsers.add_parser("mutate", help="mutation score of the firmware under a test "
                              "selection", description=__doc__.split("\n")[0])
    p.add_argument("--firmware", choices=list(sites.FIRMWARES), default="dspid",
                   help="the sources to mutate: firmware/dspid, firmware/dsodo or "
                   "firmware/common (built into both nodes) (default dspid)")
    p.add_argument("--tests", metavar="PATHS",
                   help='the pytest selection, paths or node ids separated by spaces '
                   '("tests/a.py tests/b.py::test_x"); required unless --list')
    p.add_argument("--keyword", metavar="EXPR", help="pytest -k EXPR within the selection")
    p.add_argument("--operators", type=_operator_list, action="extend", metavar="A,B",
                   help=f"only these operators (comma-separated, repeatable): "
                   f"{', '.join(OPERATORS)}")
    p.add_argument("--files", action="append", metavar="GLOB",
                   help="only sites in files matching GLOB (against firmware/dspid/x.c, "
                   "dspid/x.c and x.c; repeatable)")
    p.add_argument("--mutant", action="append", metavar="ID",
                   help="only this mutant (repeatable; --list prints the ids)")
    p.add_argument("--seed", type=non_negative_int, default=1,
                   help="seed of the sample --limit draws (default 1)")
    p.add_argument("--limit", type=positive_int,
                   help="at most N mutants, drawn reproducibly with --seed (default: all)")
    p.add_argument("--jobs", type=positive_int, default=1,
                   help="mutants built and tested at once (default 1)")
    p.add_argument("--timeout", type=positive_seconds, metavar="S",
                   help=f"per-mutant test timeout, counted as killed (default "
                   f"{run.TIMEOUT_FACTOR:g} x the unmutated run + {run.TIMEOUT_MARGIN_S:g} s)")
    p.add_argument("--out", type=Path, default=OUT,
                   help=f"report.json and survivors/*.diff go here (default {OUT})")
    p.add_argument("--equivalents", type=Path,
                   help="equivalent mutants, id and reason (default "
                   "fixtures/mutants/equivalent.toml)")
    p.add_argument("--min-score", type=_fraction, metavar="X",
                   help="exit 1 when the score is below X (0..1), for CI")
    p.add_argument("--list", action="store_true",
                   help="print the mutants (id, site, operator, change) and stop")
    p.add_argument("--work", type=Path, help="folder for the per-mutant build folders "
                   "(default: a temporary folder)")
    p.add_argument("--keep", action="store_true",
                   help="keep the per-mutant folders (their path is printed)")
    p.set_defaults(func=main)
    return p


def _err(msg: str, status: int = 2) -> int:
    print(f"hil mutate: {msg}", file=sys.stderr)
    return status


def _selection(text: str, root: Path) -> list[str]:
    """The --tests items, checked: each path exists; relative to the checkout when inside."""
    items = shlex.split(text)
    if not items:
        raise sites.MutateError("--tests is empty: give test files or node ids")
    out = []
    for item in items:
        if item.startswith("-"):
            raise sites.MutateError(f"--tests {item!r}: give paths or node ids only (use "
                                    "--keyword for -k)")
        path, sep, rest = item.partition("::")
        p = Path(path).resolve()
        if not p.exists():
            raise sites.MutateError(f"--tests {path}: no such file or folder (from "
                                    f"{Path.cwd()}); give test paths such as "
                                    "tests/test_dspid_safety.py")
        shown = p.relative_to(root) if p.is_relative_to(root) else p
        out.append(f"{shown}{sep}{rest}")
    return out


def _command(args: argparse.Namespace, tests: list[str]) -> str:
    parts = ["hil", "mutate", "--firmware", args.firmware, "--tests", " ".join(tests)]
    if args.keyword:
        parts += ["--keyword", args.keyword]
    if args.operators:
        parts += ["--operators", ",".join(args.operators)]
    for g in args.files or []:
        parts += ["--files", g]
    for m in args.mutant or []:
        parts += ["--mutant", m]
    if args.limit:
        parts += ["--limit", str(args.limit), "--seed", str(args.seed)]
    parts += ["--jobs", str(args.jobs)]
    if args.timeout:
        parts += ["--timeout", f"{args.timeout:g}"]
    if args.min_score is not None:
        parts += ["--min-score", f"{args.min_score:g}"]
    if args.equivalents:
        parts += ["--equivalents", str(args.equivalents)]
    parts += ["--out", str(args.out)]
    return shlex.join(parts)


def _progress(o: run.Outcome, done: int, total: int) -> None:
    width = len(str(total))
    what = (o.detail.splitlines() or [""])[0] if o.status in (
        run.STILLBORN, run.KILLED, run.TIMEOUT, run.ERROR, run.UNUSED) else ""
    times = "" if o.status == run.EQUIVALENT else \
        f" (build {o.build_s:.1f} s, tests {o.test_s:.1f} s)"
    tail = f": {' '.join(what.split())[:100]}" if what else ""
    print(f"[{done:>{width}}/{total}] {o.status:<10} {o.mutant.id}  {o.mutant.site}{times}"
          f"{tail}", file=sys.stderr, flush=True)


def main(args: argparse.Namespace) -> int:
    """Run `hil mutate`; SIGINT and SIGTERM stop it, the test runs under way with it."""
    from hil.fuzz.campaign import Terminated, sigterm_interrupts

    try:
        with sigterm_interrupts():
            return _main(args)
    except KeyboardInterrupt as exc:
        term = isinstance(exc, Terminated)
        print(f"hil mutate: {'terminated (SIGTERM)' if term else 'interrupted (SIGINT)'}: "
              "the test runs under way were stopped, no report written", file=sys.stderr)
        return 143 if term else 130


def _main(args: argparse.Namespace) -> int:
    t0 = time.monotonic()
    try:
        root = locations.require_checkout("hil mutate")
    except locations.NotACheckout as e:
        return _err(str(e))
    fw_root = root / "firmware"
    try:
        found = sites.enumerate_mutants(args.firmware, fw_root, args.operators, args.files)
        if not found:
            what = f" in files matching {', '.join(args.files)}" if args.files else ""
            ops = f" for {', '.join(args.operators)}" if args.operators else ""
            return _err(f"nothing to mutate: no site in firmware/{args.firmware}{what}{ops}; "
                        f"`hil mutate --firmware {args.firmware} --list` prints every site")
        chosen = (sites.select(found, args.mutant) if args.mutant
                  else sites.sample(found, args.limit, args.seed))
        if args.list:
            for m in chosen:
                print(f"{m.id}\t{m.site}\t{m.operator}\t{m.original} -> {m.replacement}")
            print(f"{len(chosen)} of {len(found)} mutants of firmware/{args.firmware}",
                  file=sys.stderr)
            return 0
        if not args.tests:
            return _err("--tests is required (the pytest selection to score), e.g. "
                        '--tests "tests/test_dspid_safety.py"; or --list to print the sites')
        tests = _selection(args.tests, root)
        problem = out_folder_problem(args.out)
        if problem:
            return _err(problem)
        eq_path = args.equivalents or equivalents.default_path()
        equivalent = (equivalents.load(eq_path)
                      if args.equivalents or eq_path.is_file() else {})
    except sites.MutateError as e:
        return _err(str(e))
    selection = tests + (["-k", args.keyword] if args.keyword else [])

    from hil.engine.process import build_dir

    reference = build_dir()
    nodes = sites.FIRMWARES[args.firmware].nodes
    if args.work:
        args.work.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="hil-mutate-", dir=args.work))
    try:
        t_build = time.monotonic()
        try:
            snapshot = build.create_snapshot(
                work / "pristine", nodes, fw_root, reference, san=reference.name == "asan",
                jobs=args.jobs, unit_tests=sites.FIRMWARES[args.firmware].unit_tests)
        except build.BuildError as e:
            return _err(str(e), 3)
        build_s = time.monotonic() - t_build
        print(f"hil mutate: built the unmutated firmware in {build_s:.1f} s; running the "
              "selection on it", file=sys.stderr, flush=True)
        base = run.run_tests(snapshot.build, selection, run.BASELINE_TIMEOUT_S, root)
        if base.status != "passed":
            return _err(f"the selection does not pass on the unmutated firmware "
                        f"({base.status}: {base.detail}); every mutant would look killed. "
                        f"Fix or narrow --tests (pytest {' '.join(selection)})")
        timeout_s = args.timeout or run.default_timeout(base.seconds)
        print(f"hil mutate: {len(chosen)} mutants, {args.jobs} at a time, timeout "
              f"{timeout_s:.0f} s each (unmutated run {base.seconds:.1f} s)",
              file=sys.stderr, flush=True)
        outcomes = run.run_mutants(chosen, snapshot, selection, work=work, cwd=root,
                                   timeout_s=timeout_s, jobs=args.jobs,
                                   equivalents=equivalent, keep=args.keep,
                                   progress=_progress)
    finally:
        if args.keep:
            print(f"hil mutate: the build folders are kept in {work}", file=sys.stderr)
        else:
            shutil.rmtree(work, ignore_errors=True)
    info = report.RunInfo(
        command=_command(args, tests), firmware=args.firmware, nodes=nodes, tests=selection,
        operators=args.operators or list(OPERATORS), files=args.files or [], seed=args.seed,
        limit=args.limit, sites=len(found), jobs=args.jobs, timeout_s=timeout_s,
        baseline_build_s=build_s, baseline_tests_s=base.seconds,
        wall_s=time.monotonic() - t0, min_score=args.min_score)
    doc = report.document(info, outcomes)
    report.write(args.out, doc, outcomes)
    print(report.summary(doc, args.out))
    if args.min_score is not None:
        if doc["score"] is None:
            return _err(f"no mutant was scored, so the score cannot reach --min-score "
                        f"{args.min_score:g}", 1)
        if doc["score"] < args.min_score:
            return _err(f"score {doc['score']:.3f} is below --min-score {args.min_score:g}: "
                        f"the survivors above want tests (docs/mutation.md)", 1)
    return 0
