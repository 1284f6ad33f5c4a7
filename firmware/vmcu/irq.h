/* The interrupt controller's interface to the core (the rest is in vmcu.h). */
#ifndef VMCU_IRQ_H
#define VMCU_IRQ_H

#include <stdint.h>

#include "vmcu.h"

/* The CPU's priority now (SR.IPL, CORCON.IPL3, DISI): 0 in the main loop. */
unsigned vmcu_irq_cpu_priority(void);
/* Read the device's vector table and hook the IFS registers. */
void vmcu_irq_attach(void);
/* Forget holds and storm counters (power-on). */
void vmcu_irq_reset(void);
/* Run every pending, enabled, unmasked, not-held ISR, highest priority first. Returns how
 * many ran. */
int vmcu_irq_dispatch(void);
/* Timed mode, at a timing point: take every pending interrupt above the CPU's priority
 * (each may be preempted in turn by a higher one). */
void vmcu_irq_preempt(void);
/* Bit i set: source i is pending and enabled with a priority above 0 and not held (what
 * wakes the CPU from Idle, whatever SR.IPL says). */
uint64_t vmcu_irq_waking(void);
/* The IFS/IEC pairs as SFR word indices (unused ones: the SFR file's sentinel, always 0). */
#define VMCU_IRQ_WORDS 4
extern uint16_t vmcu_irq_ifs_w[VMCU_IRQ_WORDS], vmcu_irq_iec_w[VMCU_IRQ_WORDS];
/* Hold windows registered (over or not): while there are none, nothing changes what may be
 * dispatched except the registers themselves. */
extern unsigned vmcu_irq_nholds;
/* The pending-and-enabled bits of every IFS/IEC pair, packed. */
static inline uint64_t vmcu_irq_pending_words(void)
{
    uint64_t p = 0;
    for (unsigned k = 0; k < VMCU_IRQ_WORDS; k++) {
        unsigned w = vmcu_sfr_shadow[vmcu_irq_ifs_w[k]] & vmcu_sfr_shadow[vmcu_irq_iec_w[k]];
        p |= (uint64_t)w << (16 * k);
    }
    return p;
}
/* Nonzero if any source is pending and enabled (the cheap test before the two above; it
 * runs on every scheduler step). */
static inline unsigned vmcu_irq_any(void)
{
    unsigned any = 0;
    for (unsigned k = 0; k < VMCU_IRQ_WORDS; k++)
        any |= (unsigned)vmcu_sfr_shadow[vmcu_irq_ifs_w[k]] & vmcu_sfr_shadow[vmcu_irq_iec_w[k]];
    return any;
}

/* The math error trap: a division by zero (points.c's vmcu_math_error_trap calls it). */
void vmcu_math_error(void);

#endif /* VMCU_IRQ_H */
