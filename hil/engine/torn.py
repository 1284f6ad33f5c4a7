"""Torn accesses the timed vmcu reports (docs/vmcu.md "Torn accesses"), named for a reader.

A finding's text gives both sites as offsets in the node's object ("code at +0x1c2a, ISR at
+0x1b05"); with the object's debug information (the host build is compiled with -g) addr2line
turns each into a function and a source line.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from hil.engine.process import SimError

_SITE = re.compile(r"\+0x([0-9a-f]+)(?: \([^)]*\))?")


class TornAccess(SimError):
    """The firmware read or wrote a value wider than 16 bits that an ISR changed or read
    halfway (two 16-bit accesses on the dsPIC30F): a race the chip would have."""

    def __init__(self, node: str, findings: list[str]) -> None:
        more = f" (and {len(findings) - 1} more)" if len(findings) > 1 else ""
        super().__init__(
            f"{node}: torn access{more}: {findings[0]}. Mask the ISR around the access (or "
            "read the value until two reads agree), docs/vmcu.md \"Torn accesses\"")
        self.node = node
        self.findings = findings


def symbolize(text: str, obj: Path) -> str:
    """The finding with each site "+0xOFF" as "function (file:line)", where addr2line can
    read obj; the text as it was otherwise."""
    offsets = [m.group(1) for m in _SITE.finditer(text)]
    exe = shutil.which("addr2line")
    if not offsets or exe is None or not obj.is_file():
        return text
    try:
        out = subprocess.run([exe, "-f", "-C", "-e", str(obj), *(f"0x{o}" for o in offsets)],
                             capture_output=True, text=True, timeout=20, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return text
    lines = out.splitlines()
    names = {}
    for k, off in enumerate(offsets):
        fn, where = (lines[2 * k: 2 * k + 2] + ["??", "??"])[:2]
        where = where.split(" (")[0]
        if where.startswith("??") and fn == "??":
            continue
        names[off] = f"{fn} ({Path(where.split(':')[0]).name}:{where.rsplit(':', 1)[-1]})"
    return _SITE.sub(lambda m: names.get(m.group(1), m.group(0)), text)
