"""Each node's payload classes, typed for tools: `mc` and `supervisor`.

The classes themselves are made at import from protocol/catalog.toml (protocol/commands.py);
this module only names the two nodes. Its companion protocol/nodes.pyi, generated from the
same catalogue by `python -m protocol.codegen` (and checked by `--check`), declares every
payload class and its fields, so type checkers and editors see `mc.SetSpeed(speed=300)` and
`mc.ReadAllReply.from_packet(pkt).counts` as typed code.
"""

from __future__ import annotations

from .commands import NODES

mc = NODES["mc"]
supervisor = NODES["supervisor"]

__all__ = ["mc", "supervisor"]
