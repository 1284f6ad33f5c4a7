"""Every reader of a recording survives every damaged byte: a seeded campaign of damaged MCAP
files (bit flips, truncations, stomped lengths, stray bytes, moved blocks: hil/capture/damage.py)
through the readers `hil decode`, `stats`, `export pcap`, `export can` and `view` use. Each
file is read or refused with a RecordingError naming it; never another exception, never a
traceback from the command line (exit 0 or 2).

10 000 files in four shards run in the suite; bench/reader_damage_bench.py runs as many as
asked and reports the peak memory.
"""

from __future__ import annotations

import contextlib
import io
import random

import pytest

from hil.capture import reading
from hil.capture.damage import damaged, read_everything, sample_recording
from hil.cli import main as cli_main

SHARDS = 4
FILES_PER_SHARD = 2500


@pytest.fixture(scope="module")
def originals(tmp_path_factory) -> list[bytes]:
    d = tmp_path_factory.mktemp("originals")
    return [sample_recording(d / "zstd.mcap", "zstd"), sample_recording(d / "raw.mcap", "")]


def test_the_undamaged_recordings_read_whole(originals, tmp_path):
    for k, data in enumerate(originals):
        p = tmp_path / f"o{k}.mcap"
        p.write_bytes(data)
        read_everything(p, tmp_path / "x.pcap")
        # 12 requests, 12 replies and the decoder's error for the stray byte after each reply
        assert len(reading.rows(p)) == 36


@pytest.mark.parametrize("shard", range(SHARDS))
def test_damaged_recordings_are_read_or_refused_by_every_reader(originals, tmp_path, shard):
    rng = random.Random(f"reader-damage-{shard}")
    refused = 0
    for k in range(FILES_PER_SHARD):
        data, what = damaged(originals[k % 2], rng)
        p = tmp_path / "d.mcap"
        p.write_bytes(data)
        try:
            read_everything(p, tmp_path / "x.pcap")
        except reading.RecordingError as e:
            assert str(p) in str(e), e
            refused += 1
        except BaseException as e:  # noqa: BLE001 - the finding, saved as a reproducer
            keep = tmp_path / f"reproducer-{shard}-{k}.mcap"
            keep.write_bytes(data)
            pytest.fail(f"file {k} of shard {shard} ({what}; saved as {keep}): "
                        f"{type(e).__name__}: {e}")
    assert refused > FILES_PER_SHARD // 10, "the damage hardly ever showed: a weak campaign"


@pytest.mark.parametrize("command", [["decode", "{p}", "--json"], ["stats", "{p}"],
                                     ["export", "pcap", "{p}", "-o", "{out}/x.pcap"],
                                     ["export", "can", "{p}", "-o", "{out}/x.asc"],
                                     ["view", "{p}", "-o", "{out}/x.rrd"]])
def test_the_commands_exit_0_or_2_on_damaged_recordings(originals, tmp_path, command,
                                                        monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "xdg"))  # rerun's config, isolated
    rng = random.Random(f"reader-cli-{command[0]}")
    p = tmp_path / "d.mcap"
    for k in range(60):
        data, what = damaged(originals[k % 2], rng)
        p.write_bytes(data)
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            rc = cli_main([a.format(p=p, out=tmp_path) for a in command])
        assert rc in (0, 2), (k, what, rc, err.getvalue())
        if rc == 2:
            assert err.getvalue().startswith("hil: ") and "Traceback" not in err.getvalue()
