/*
 * The timed-mode tests (docs/vmcu.md "Time", "Watchdog and resets"): timed_fw.c is the
 * firmware under test, compiled with the timing points and linked with resettable data like a
 * node's; test_timed.c drives it and checks what happened. The firmware reports through
 * note(), which lives in the test driver's memory (a reset does not clear it).
 */
#ifndef TIMED_H
#define TIMED_H

#include <stdint.h>

enum {
    N_T1_IN = 1, N_T1_OUT, N_T2_IN, N_T2_OUT, N_T3_IN, N_T3_OUT, N_INT0_IN, N_INT1_IN,
    N_MAIN, N_DISI, N_DONE, N_START, N_VALUES, N_DISI_BIT, N_IPL
};

/* Driver side (test_timed.c). */
void note(int what, long value);

/* Firmware side (timed_fw.c); each returns when its scenario is over. */
void fw_nesting(int nstdis, unsigned prio_t2, unsigned prio_t3);
unsigned fw_main_preempted(unsigned iterations);
void fw_latency(void);
void fw_disi(uint16_t cycles);
/* A critical section written as SR.IPL = 7 (with nesting on or off, NSTDIS), INT0 at
 * priority 5 pending inside it: notes the IPL read back, N_INT0_IN if taken inside, N_DONE. */
void fw_ipl_section(int nstdis);
long fw_shared_counter(unsigned iterations, int protect);
/* A 32-bit value shared with the T1 ISR (the ISR writes it, or reads it); the mixed values
 * the reader saw (torn accesses). */
unsigned fw_wide_shared(unsigned iterations, int isr_writes, int protect);
void fw_busy_wait(uint16_t period);
unsigned fw_delay(uint32_t cycles);
/* Under vmcu_run_firmware(): main() of the watchdog and reset tests. */
int fw_wdt_main(void);
int fw_reset_main(void);
/* What fw_reset_main does on its first start: 1 RESET instruction, 2 wait for a reset from
 * outside, 3 enable an interrupt that has no ISR, 4 divide by zero (no _MathError); fw_wdt_main: 1 spin without CLRWDT, 2 spin
 * with CLRWDT, 3 sleep in Idle() with nothing to wake it. */
extern int fw_how;         /* in the driver's memory, which no reset touches */
extern unsigned fw_starts; /* how often main() started */

#endif /* TIMED_H */
