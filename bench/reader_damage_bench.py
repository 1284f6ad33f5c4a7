"""Damaged recordings through every reader, as many as asked: files a second, how many were
refused, and the peak memory (the target: 10^6 files, 0 exceptions other than RecordingError,
peak RSS under 200 MB).

    .venv/bin/python bench/reader_damage_bench.py [--files 100000] [--seed 1]

The files are made by hil/capture/damage.py from two small recordings (zstd and uncompressed)
and read as tests/test_readers_survive_damage.py reads them. A file that raises anything else
is saved beside the output (`reproducer-N.mcap`) and counted; the exit status is 1 if any was.
"""

from __future__ import annotations

import argparse
import random
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hil.capture import reading  # noqa: E402
from hil.capture.damage import damaged, read_everything, sample_recording  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--files", type=int, default=100_000, help="damaged files (default 100000)")
    ap.add_argument("--seed", default="1", help="the campaign's seed (default 1)")
    ap.add_argument("--keep", type=Path, default=Path("out/reader-damage"),
                    help="where reproducers go (default out/reader-damage)")
    args = ap.parse_args(argv)
    if args.files < 1:
        ap.error("--files must be 1 or more")
    with tempfile.TemporaryDirectory(prefix="reader-damage-") as tmp:
        d = Path(tmp)
        originals = [sample_recording(d / "zstd.mcap", "zstd"),
                     sample_recording(d / "raw.mcap", "")]
        rng = random.Random(f"reader-damage-bench-{args.seed}")
        refused = findings = 0
        p = d / "d.mcap"
        t0 = time.monotonic()
        for k in range(args.files):
            data, what = damaged(originals[k % 2], rng)
            p.write_bytes(data)
            try:
                read_everything(p, d / "x.pcap")
            except reading.RecordingError:
                refused += 1
            except BaseException as e:  # noqa: BLE001 - a finding
                findings += 1
                args.keep.mkdir(parents=True, exist_ok=True)
                keep = args.keep / f"reproducer-{k}.mcap"
                keep.write_bytes(data)
                print(f"file {k} ({what}): {type(e).__name__}: {e} -> {keep}", file=sys.stderr)
        seconds = time.monotonic() - t0
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{args.files} damaged recordings in {seconds:.1f} s ({args.files / seconds:.0f}/s): "
          f"{refused} refused with RecordingError, {args.files - refused - findings} read, "
          f"{findings} other exception(s); peak RSS {peak_mb:.0f} MB "
          f"(target: 0 other exceptions, under 200 MB)")
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
