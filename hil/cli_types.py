"""Argument types shared by the `hil` subcommands: refuse nonsense before any work starts."""

from __future__ import annotations

import argparse
import math
import os
import re
from pathlib import Path


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None


def positive_int(text: str) -> int:
    """A whole number >= 1 (a count of cases, a batch size)."""
    n = _int(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n} is not allowed: give a whole number >= 1")
    return n


def non_negative_int(text: str) -> int:
    """A whole number >= 0 (0 meaning 'none' or 'automatic', as the option says)."""
    n = _int(text)
    if n < 0:
        raise argparse.ArgumentTypeError(f"{n} is not allowed: give a whole number >= 0")
    return n


def _seconds(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text} is not allowed: give a finite number of "
                                         "seconds")
    return x


def positive_seconds(text: str) -> float:
    """A duration > 0 s (a lease, a timeout)."""
    x = _seconds(text)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: give seconds > 0")
    return x


def non_negative_seconds(text: str) -> float:
    """A duration >= 0 s (0 meaning 'none' or 'until stopped', as the option says)."""
    x = _seconds(text)
    if x < 0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: give seconds >= 0")
    return x


def tcp_port(text: str) -> int:
    """A TCP port to listen on: 1..65535, or 0 for a free one the system picks."""
    n = _int(text)
    if not 0 <= n <= 65535:
        raise argparse.ArgumentTypeError(f"{n} is not a TCP port: give 1..65535 (0: a free "
                                         "one)")
    return n


def regex(text: str) -> str:
    """A regular expression that compiles (the pattern itself is kept)."""
    try:
        re.compile(text)
    except re.error as e:
        raise argparse.ArgumentTypeError(f"{text!r} is not a regular expression: {e}") from None
    return text


def non_empty(text: str) -> str:
    """A value that must say something (an empty one would silently mean the default)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty value is not allowed: give one, or leave "
                                         "the option out for its default")
    return text


def out_folder_problem(out: Path, option: str = "--out") -> str | None:
    """Why `out` cannot be an output folder (it is created when missing), or None."""
    if out.exists() and not out.is_dir():
        return f"{option} {out}: is a file, not a folder; give a folder (created when missing)"
    parent = out
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        return f"{option} {out}: {parent} is a file, so the folder cannot be created there"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"{option} {out}: {parent} is not writable; give a folder you can write to"
    return None
