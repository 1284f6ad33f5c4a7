"""The chips and the model that turns avr-gcc objects into dsPIC30F estimates (docs/xc16.md
"Resource budgets"). Every number the budget tool assumes is here, with the reason for it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Chip:
    """One dsPIC30F part: its program memory in 24-bit instruction words and its data RAM."""

    name: str
    flash_words: int
    ram_bytes: int
    datasheet: str

    @property
    def flash_bytes(self) -> int:
        """Program memory in bytes (3 per instruction word), as the data sheets count it."""
        return self.flash_words * FLASH_BYTES_PER_WORD


FLASH_BYTES_PER_WORD = 3  # one dsPIC instruction word is 24 bits

# Microchip data sheets DS70135 (dsPIC30F4011/4012) and DS70138 (dsPIC30F2011/2012/3012/3013).
CHIPS: dict[str, Chip] = {
    "dsPIC30F4012": Chip("dsPIC30F4012", 16 * 1024, 2048, "DS70135"),
    "dsPIC30F3013": Chip("dsPIC30F3013", 8 * 1024, 2048, "DS70138"),
}

# ------------------------------------------------------------------ stack frames
# A function's frame from its .su entry (avr-gcc -fstack-usage: the AVR return address, the
# registers the prologue pushes and the locals), rebuilt for the dsPIC with XC16's conventions:
DSPIC_RETURN = 4  # CALL pushes the 24-bit return address as two 16-bit words
DSPIC_LNK = 2  # LNK pushes the old frame pointer W14 (counted for every function)
DSPIC_SAVED_MAX = 12  # callee-saved W8-W13, 2 bytes each: a prologue saves no more
# Each byte register the AVR pushes counts as one 16-bit word pushed on the dsPIC (a uint8_t
# kept in a callee-saved register takes a whole W register there), up to DSPIC_SAVED_MAX.
DSPIC_BYTES_PER_AVR_PUSH = 2

# An interrupt on the dsPIC30F: the hardware pushes PC and SR (two words), and XC16's prologue
# of a handler that calls functions saves the caller-saved W0-W7 (16 bytes), RCOUNT (2) and
# W14 with LNK (2), and PSVPAG/CORCON when the handler or a callee changes them (4 more, kept
# here so the figure is an upper bound): 24 bytes. The handler's own callee-saved registers and
# locals come from its .su entry like any function's; the call overhead (return address, LNK)
# of that entry is replaced by these.
ISR_ENTRY = 4
ISR_PROLOGUE = 24

# The firmware's stand-ins for single dsPIC instructions (firmware/vmcu/include/vmcu_sfr.h:
# Idle() is PWRSAV, ClrWdt() CLRWDT, Reset() RESET, __builtin_disi() DISI): no call, no frame.
INTRINSICS = frozenset({"vmcu_idle", "vmcu_clrwdt", "vmcu_reset_instruction", "vmcu_disi"})

# avr-gcc's switch-table helpers jump into a case label of the function that jumped to them:
# their indirect jump is no call through a function pointer.
TABLE_JUMPS = frozenset({"__tablejump__", "__tablejump2__"})

# The firmware's main() is renamed for the host and the 16-bit check (-Dmain=...).
MAIN_NAMES = ("vmcu_firmware_main", "main")

# ------------------------------------------------------------------ RAM
# The static figure is XC16's own layout of the variables (budget_layout: the types from the
# debug information, every object of 2 bytes or more on an even address), so it needs no
# allowance beyond the few bytes the C library may add (errno). The stack figure is the
# estimate: frames rebuilt by rule from the AVR's -Os code, the library's frames from avr-libc.
# The margin kept free on top of both is therefore a share of the stack estimate: a quarter
# of it, at least MIN_MARGIN bytes, rounded up to a whole word. It covers the estimate's errors
# (XC16's -O1 frames, its own libm), errno, and the words the stack-error trap pushes past
# SPLIM.
STACK_MARGIN_FRACTION = 0.25
MIN_MARGIN = 32
# The XC16 link's --stack (the least room it must leave for the stack, or it fails) is each
# firmware's own (XC16_STACK in dspid/rules.mk and dsodo/rules.mk, passed as --link-stack); a
# firmware's RAM need counts at least that much stack. Without one given, this:
LINK_MIN_STACK = 256

# ------------------------------------------------------------------ flash
# The dsPIC30F's reset vector and both interrupt vector tables fill program addresses
# 0x000000-0x0000FF: 128 instruction words before the first line of code.
VECTOR_WORDS = 128
# Constants (.rodata, switch tables) stay in program memory, read through the PSV window,
# which shows the low 16 bits of each word: 2 bytes per word. XC16's data-initialisation
# template for .data is counted the same way.
CONST_BYTES_PER_WORD = 2
# How close to the chip's flash the figure may come before the tool says so (no failure: the
# figure over-counts, see docs/xc16.md).
FLASH_WARN_FRACTION = 0.90


def ram_margin(stack_worst: int) -> int:
    """The bytes of RAM kept free on top of the static data and the stack estimate: a quarter
    of the estimate, at least MIN_MARGIN, rounded up to even."""
    quarter = -(-stack_worst * int(STACK_MARGIN_FRACTION * 100) // 100)
    return max(MIN_MARGIN, quarter + quarter % 2)


def dspic_frame(avr_su: int, avr_pushes: int, avr_return: int) -> int:
    """A function's dsPIC frame from its AVR one: return address, LNK, saved words, locals."""
    return DSPIC_RETURN + DSPIC_LNK + dspic_body(avr_su, avr_pushes, avr_return)


def dspic_body(avr_su: int, avr_pushes: int, avr_return: int) -> int:
    """The part of a dsPIC frame below the call overhead: saved W8-W13 and the locals."""
    locals_ = avr_su - avr_return - avr_pushes
    if locals_ < 0:
        raise ValueError(
            f"a .su frame of {avr_su} B is smaller than its {avr_pushes} pushes and the "
            f"{avr_return}-byte return address"
        )
    saved = min(avr_pushes * DSPIC_BYTES_PER_AVR_PUSH, DSPIC_SAVED_MAX)
    return saved + (locals_ + 1) // 2 * 2
