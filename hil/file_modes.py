"""The modes a new file or folder gets from open() and mkdir() under the process's umask, for
files made through mkstemp/mkdtemp (which make them private) that replace or become ordinary
output."""

from __future__ import annotations

import os


def umask() -> int:
    """The process's umask (read without changing it for longer than the call)."""
    mask = os.umask(0o22)
    os.umask(mask)
    return mask


def new_file_mode() -> int:
    """What open() gives a new file: 0o666 less the umask (0o644 under the usual 022)."""
    return 0o666 & ~umask()


def new_dir_mode() -> int:
    """What mkdir() gives a new folder: 0o777 less the umask."""
    return 0o777 & ~umask()
