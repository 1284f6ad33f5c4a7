"""The one progress bar of the harness: tqdm, on stderr, silent when disabled.

Every long-running command (`hil run`/`demo`'s virtual time, `hil fuzz`'s cases) draws its
bar through `progress_bar`, so they look and behave alike: redrawn in place on a terminal,
nothing when turned off (`--no-progress`, `--json`) or, with enabled=None, when stderr is
not a terminal (CI logs, pipes).
"""

from __future__ import annotations

import sys
from typing import Never, TextIO

from tqdm import tqdm


def progress_bar(total: int, *, unit: str, desc: str, enabled: bool | None = True,
                 stream: TextIO | None = None) -> tqdm[Never]:
    """A bar counting up to `total` `unit`s. enabled=False: no output at all; None: a bar
    only when the stream is a terminal. The bar is removed from the screen when closed."""
    return tqdm(total=total, unit=unit, desc=desc, leave=False,
                file=stream if stream is not None else sys.stderr,
                disable=None if enabled is None else not enabled)


__all__ = ["progress_bar"]
