"""Pin names: the one map of the harness.

Two sets of names meet in the harness, and this module holds both and how other spellings map
onto them:

* the boards' pins as the virtual dsPIC30F names them (firmware/vmcu/board_dspid.c and
  board_dsodo.c: the engine, `hil sim`, bench files and captures of the engine use these;
  tests/test_types_and_sources.py keeps the two lists equal to the C tables);
* the supervisor's two lines to one controller as the rig drives them (`rig.set_pin`,
  hil/emulators/supervisor_bus.py): CHIP_SELECT and TX_ENABLE.

Anything else that names a pin (the real-time simulator's JSON lines, the datasheet's port
pins, upper-case LED1/LED2 in older captures) goes through `canonical`.
"""

from __future__ import annotations

# The dsPID board (dsPIC30F4012): inputs the supervisor drives ...
HEARTBEAT = "heartbeat"  # RE8/INT0, a rising edge every 1 ms
TXEN = "txen"  # RD0/INT1, high: this controller may drive TX
CS = "cs"  # RB3/CN5, high: selected (the `I` command is honoured)
DSPID_INPUTS = (HEARTBEAT, TXEN, CS)
# ... and outputs the harness observes.
LED1 = "led1"  # RE3: the alive blink
LED2 = "led2"  # RE4: lit while the latched status is an error
HBRIDGE = "hbridge"  # RE2: the H-bridge enable
TX = "tx"  # RC13/U1ATX: 1 driven, 0 three-state
DSPID_OUTPUTS = (LED1, LED2, HBRIDGE, TX)
LEDS = (LED1, LED2)

# The dsODO board (dsPIC30F3013), as its vmcu board names its pins.
DSODO_INPUTS = ("obstacle",)
DSODO_OUTPUTS = ("cs1", "txen1", "cs2", "txen2", "hb", LED2, LED1, "clk", TX, "tx2")

# The supervisor's lines to one controller, as the rig and its bus emulator name them.
CHIP_SELECT = "chip_select"  # to the controller's CS
TX_ENABLE = "tx_enable"  # to the controller's TXEN

# Other spellings -> the names above.
ALIASES: dict[str, str] = {
    "LED1": LED1,
    "RE3": LED1,
    "LED2": LED2,
    "RE4": LED2,
    "RE2": HBRIDGE,
    "TX": TX,
    "INT1": TX_ENABLE,
}


def canonical(name: str) -> str:
    """The harness's name of a pin given in any known spelling (unknown names unchanged)."""
    return ALIASES.get(name, name)


__all__ = [
    "ALIASES",
    "CHIP_SELECT",
    "CS",
    "DSODO_INPUTS",
    "DSODO_OUTPUTS",
    "DSPID_INPUTS",
    "DSPID_OUTPUTS",
    "HBRIDGE",
    "HEARTBEAT",
    "LED1",
    "LED2",
    "LEDS",
    "TX",
    "TXEN",
    "TX_ENABLE",
    "canonical",
]
