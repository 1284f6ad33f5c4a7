"""The bring-up station's names and defaults, in a module that imports nothing heavy.

`hil --help` registers every subcommand, so `hil bringup`'s parser must not import OpenHTF
(which also installs its own Ctrl-C handler at import) or SQLAlchemy: its options' defaults
come from here, and the modules that use them import them from here too.
"""

from __future__ import annotations

from pathlib import Path

#: where the station writes its records unless told otherwise (--out)
DEFAULT_OUT = Path("out/bringup")
#: a serial number as the labels print it: letters, digits and dashes, 4..32 characters
SERIAL_PATTERN = r"[A-Z0-9][A-Z0-9-]{3,31}"
#: the station database's file name in the records folder (SQLite, the default)
SQLITE_NAME = "bringup.sqlite"
