/*
 * How firmware code reaches the virtual dsPIC30F's registers and builtins.
 *
 * A register name is an element of the SFR file, plain memory as on the chip. The point
 * compiler (firmware/vmcu/tools/points.py) puts a call to the vmcu in front of every volatile
 * load and store of the firmware's code, so the vmcu sees each register access as it
 * happens: a load brings the register up to the current virtual time first (TMR2, POSCNT,
 * ADCBUFx, PORTx ...), a store is committed right after it (the register's model runs), a
 * FIFO read pops, a transmit-register write is pushed. ISR exit and Idle() commit too, so the
 * firmware never needs to know it is simulated. docs/vmcu.md has the details.
 */
#ifndef VMCU_SFR_H
#define VMCU_SFR_H

#include <stdint.h>

/* Bit-field views alias the 16-bit register storage (as XC16's SFR structs do). */
#define VMCU_MAY_ALIAS __attribute__((__may_alias__))
#if defined(__x86_64__) || defined(__i386__)
#define VMCU_SFR_LOCAL __attribute__((visibility("hidden")))
#else
#define VMCU_SFR_LOCAL /* the 16-bit check build (make check16) only compiles */
#endif

/* The SFR file: word w is the register at address 2w (0x0000..0x07FF), one word more at the
 * end that is never a register. */
extern volatile uint16_t vmcu_sfr_file[1025] VMCU_SFR_LOCAL;

/* PWRSAV #1: sleep until an interrupt; virtual time passes only here. */
void vmcu_idle(void);
/* PWRSAV #0: modelled as Idle() (peripherals keep running; docs/vmcu.md). */
void vmcu_sleep(void);
/* CLRWDT: restarts the watchdog. */
void vmcu_clrwdt(void);
/* RESET: the device resets in place (RCON.SWR) and main() starts again. */
__attribute__((noreturn)) void vmcu_reset_instruction(void);
/* A delay loop of n instruction cycles (interrupts are taken meanwhile). */
void vmcu_delay_cycles(uint32_t n);
/* DISI #n: interrupts of priority 1-6 held off for n + 1 cycles. */
void vmcu_disi(unsigned n);

#define Idle() vmcu_idle()
#define Sleep() vmcu_sleep()
#define ClrWdt() vmcu_clrwdt()
#define Nop() ((void)0)
#define Reset() vmcu_reset_instruction()
#define __builtin_nop() ((void)0)
#define __builtin_disi(n) vmcu_disi(n)
#define __builtin_clrwdt() vmcu_clrwdt()
#define __delay32(n) vmcu_delay_cycles((uint32_t)(n))

/* XC16's ISR attributes: on the host an ISR is a plain function the vmcu calls. */
#define _ISR
#define _ISRFAST
#define _NOPSV

/* XC16's CPU priority helpers (SR.IPL). */
#define SET_CPU_IPL(ipl) \
    do { \
        SRbits.IPL = (ipl); \
    } while (0)
#define SET_AND_SAVE_CPU_IPL(save_to, ipl) \
    do { \
        (save_to) = SRbits.IPL; \
        SRbits.IPL = (ipl); \
    } while (0)
#define RESTORE_CPU_IPL(saved_to) SET_CPU_IPL(saved_to)

/* The firmware's main(), renamed by -Dmain=vmcu_firmware_main; the vmcu's own main() calls
 * it once the control link is up. */
int vmcu_firmware_main(void);

#endif /* VMCU_SFR_H */
