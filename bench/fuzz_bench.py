"""Fuzzing throughput: oracle-checked campaign cases per second through the simulated dsPID
(one worker = one core: a Python process and its sim process), and libFuzzer exec/s on the
C receive path.

    .venv/bin/python bench/fuzz_bench.py [--cases 20000] [--seconds 10] [--json]

Targets (docs/fuzzing.md): >= 20 000 cases/s per core, >= 1 000 000 libFuzzer exec/s. The
figures are reported as measured; the machine is shared, so run it on a quiet one.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hil.fuzz.campaign import Config, run  # noqa: E402


def campaign_rate(cases: int, jobs: int, timing: str = "zero") -> dict:
    """Cases/s of a full-fault campaign (model + sim + oracle), seed 1, the sim in the time
    model `timing` (the campaign's default is zero-time)."""
    with tempfile.TemporaryDirectory() as d:
        t0 = time.monotonic()
        r = run(Config(cases=cases, seed=1, jobs=jobs, minimise=False, reproducers=Path(d),
                       timing=timing))
        wall = time.monotonic() - t0
    return {"jobs": jobs, "timing": timing, "cases": r.cases, "failed": r.failed,
            "findings": len(r.findings), "unjudged": len(r.unjudged), "wall_s": round(wall, 2),
            "cases_per_s": round(r.cases / wall),
            "cases_per_s_per_core": round(r.cases / wall / jobs),
            "virtual_s": round(r.virtual_s, 1)}


def libfuzzer_rate(harness: str, seconds: int) -> dict | None:
    """exec/s of the uninstrumented-checker libFuzzer build over `seconds`."""
    exe = ROOT / "build" / "fuzz" / f"fuzz_{harness}_fast"
    if not exe.exists():
        return None
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run(
            [str(exe), f"-max_total_time={seconds}", "-max_len=68", "-print_final_stats=1",
             f"-dict={ROOT / 'firmware/fuzz/protocol.dict'}", d,
             str(ROOT / "fixtures/fuzz/corpus" / harness)],
            capture_output=True, text=True)
    m = re.search(r"average_exec_per_sec:\s+(\d+)", out.stderr)
    return {"harness": harness, "exec_per_s": int(m.group(1)) if m else None,
            "seconds": seconds, "max_len": 68}


def main() -> int:
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", type=int, default=20000)
    ap.add_argument("--seconds", type=int, default=10)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = {"campaign": [campaign_rate(args.cases, 1), campaign_rate(args.cases, 2)],
           "libfuzzer": [x for h in ("receiver", "port") if (x := libfuzzer_rate(h, args.seconds))]}
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    for c in res["campaign"]:
        print(f"campaign, {c['jobs']} worker(s): {c['cases_per_s']} cases/s "
              f"({c['cases_per_s_per_core']} per core; target 20000), {c['cases']} cases, "
              f"{c['failed']} failed, {c['virtual_s']} s virtual in {c['wall_s']} s")
    for f in res["libfuzzer"]:
        print(f"libFuzzer fuzz_{f['harness']}_fast: {f['exec_per_s']} exec/s "
              f"(target 1000000, inputs <= {f['max_len']} bytes)")
    if not res["libfuzzer"]:
        print("libFuzzer: build/fuzz/fuzz_*_fast missing (make -C firmware fuzz)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
