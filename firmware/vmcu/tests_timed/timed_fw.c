/*
 * Firmware of the timed-mode tests: ISRs that record when they run, and main-loop scenarios.
 * Built with the timing points (vmcu/rules.mk), so its code takes virtual time.
 */
#include "target.h"
#include "timed.h"
#include "vmcu.h" /* vmcu_now and vmcu_horizon, to bound the scenarios */
#include "proto_catalog.h"

/* The vmcu's clock, read afresh each time: the compiler may keep a plain global in a register
 * across the points (their calls do not touch the firmware's memory, as on the chip). */
#define NOW (*(volatile const vmcu_time_t *)&vmcu_now)
#define HORIZON (*(volatile const vmcu_time_t *)&vmcu_horizon)

static volatile uint8_t done;
static volatile unsigned t2_spin = 300, t1_count;
static volatile long shared;
static volatile int t1_increments;
/* A 32-bit value whose two halves are always equal when it is whole (k * 0x10001), shared
 * between the main loop and the T1 ISR: two 16-bit accesses each on the dsPIC30F. */
static volatile uint32_t wide;
static volatile int t1_wide; /* 1: the ISR writes `wide`, 2: it reads it */
static volatile unsigned wide_mixed;

static int mixed(uint32_t v)
{
    return (v >> 16) != (v & 0xFFFFu);
}

ISR(_T1Interrupt)
{
    note(N_T1_IN, 0);
    IFS0bits.T1IF = 0;
    t1_count++;
    if (t1_increments)
        shared++;
    if (t1_wide == 1) {
        wide = (t1_count & 0x7FFFu) * 0x10001u;
    } else if (t1_wide == 2) {
        uint32_t v = wide;
        if (mixed(v))
            wide_mixed++;
    }
    note(N_T1_OUT, 0);
}

ISR(_T2Interrupt)
{
    note(N_T2_IN, 0);
    IFS0bits.T2IF = 0;
    T2CON = 0;
    for (volatile unsigned i = 0; i < t2_spin; i++) {
    }
    note(N_T2_OUT, 0);
}

ISR(_T3Interrupt)
{
    note(N_T3_IN, 0);
    IFS0bits.T3IF = 0;
    T3CON = 0;
    done = 1;
    note(N_T3_OUT, 0);
}

ISR(_INT0Interrupt)
{
    note(N_INT0_IN, 0);
    IFS0bits.INT0IF = 0;
    done = 1;
}

ISR(_INT1Interrupt)
{
    note(N_INT1_IN, 0);
    IFS1bits.INT1IF = 0;
}

static void wait_done(void)
{
    while (!done && NOW < HORIZON)
        Idle();
}

void fw_nesting(int nstdis, unsigned prio_t2, unsigned prio_t3)
{
    done = 0;
    INTCON1bits.NSTDIS = nstdis ? 1 : 0;
    IPC1bits.T2IP = prio_t2 & 7u;
    IPC1bits.T3IP = prio_t3 & 7u;
    PR2 = 1000;
    PR3 = 1500; /* T3 matches while the T2 ISR spins */
    IEC0bits.T2IE = 1;
    IEC0bits.T3IE = 1;
    T2CON = 0x8000;
    T3CON = 0x8000;
    wait_done();
    while (NOW < HORIZON && (IFS0bits.T2IF || IFS0bits.T3IF))
        Idle();
}

unsigned fw_main_preempted(unsigned iterations)
{
    t1_count = 0;
    IPC0bits.T1IP = 1;
    PR1 = 499;
    IEC0bits.T1IE = 1;
    T1CON = 0x8000;
    for (volatile unsigned i = 0; i < iterations; i++) {
    }
    unsigned seen = t1_count; /* ISRs that ran inside the loop, which never slept */
    T1CON = 0;
    IEC0bits.T1IE = 0;
    return seen;
}

void fw_latency(void)
{
    done = 0;
    INTCON2bits.INT0EP = 0;
    IPC0bits.INT0IP = 4;
    IFS0bits.INT0IF = 0;
    IEC0bits.INT0IE = 1;
    while (!done && NOW < HORIZON)
        (void)PORTB; /* one register access a turn */
    note(N_MAIN, 0);
}

void fw_disi(uint16_t cycles)
{
    done = 0;
    INTCON2bits.INT0EP = 0;
    INTCON2bits.INT1EP = 0;
    IPC0bits.INT0IP = 5;
    IPC4bits.INT1IP = 7;
    IEC0bits.INT0IE = 1;
    IEC1bits.INT1IE = 1;
    while (NOW < 10000u)
        (void)PORTB;
    __builtin_disi(cycles);
    note(N_DISI, (long)DISICNT);
    note(N_DISI_BIT, (long)INTCON2bits.DISI);
    while (!done && NOW < HORIZON)
        (void)PORTB;
    note(N_DONE, 0);
    note(N_DISI_BIT, (long)INTCON2bits.DISI);
}

void fw_ipl_section(int nstdis)
{
    done = 0;
    INTCON1bits.NSTDIS = nstdis ? 1 : 0;
    INTCON2bits.INT0EP = 0;
    IPC0bits.INT0IP = 5;
    IFS0bits.INT0IF = 0;
    IEC0bits.INT0IE = 1;
    SRbits.IPL = 7; /* "no interrupt from here on" */
    note(N_IPL, (long)SRbits.IPL);
    while (NOW < 20000u)
        (void)PORTB; /* the INT0 edge comes meanwhile */
    note(N_DONE, 0);
    SRbits.IPL = 0;
    while (!done && NOW < HORIZON)
        (void)PORTB;
    INTCON1bits.NSTDIS = 0;
}

long fw_shared_counter(unsigned iterations, int protect)
{
    shared = 0;
    t1_count = 0;
    t1_increments = 1;
    IPC0bits.T1IP = 3;
    PR1 = 150;
    IEC0bits.T1IE = 1;
    T1CON = 0x8000;
    for (unsigned i = 0; i < iterations; i++) {
        if (protect)
            IEC0bits.T1IE = 0;
        shared = shared + 1; /* a read, then a write: an ISR may come between */
        if (protect)
            IEC0bits.T1IE = 1;
    }
    T1CON = 0;
    IEC0bits.T1IE = 0;
    t1_increments = 0;
    return shared - (long)t1_count - (long)iterations; /* 0 when nothing was lost */
}

unsigned fw_wide_shared(unsigned iterations, int isr_writes, int protect)
{
    wide = 0;
    wide_mixed = 0;
    t1_count = 0;
    t1_wide = isr_writes ? 1 : 2;
    IPC0bits.T1IP = 3;
    PR1 = 197; /* the ISR with its context takes about 70 cycles: the main loop gets the rest */
    IEC0bits.T1IE = 1;
    T1CON = 0x8000;
    for (unsigned i = 0; i < iterations; i++) {
        if (protect)
            IEC0bits.T1IE = 0;
        if (isr_writes) {
            uint32_t v = wide; /* the low half, then the high half */
            if (mixed(v))
                wide_mixed++;
        } else {
            wide = (i & 0x7FFFu) * 0x10001u; /* the low half, then the high half */
        }
        if (protect)
            IEC0bits.T1IE = 1;
    }
    T1CON = 0;
    IEC0bits.T1IE = 0;
    t1_wide = 0;
    return wide_mixed; /* mixed values the reader saw */
}

void fw_busy_wait(uint16_t period)
{
    IEC0bits.T1IE = 0;
    IFS0bits.T1IF = 0;
    PR1 = period;
    note(N_START, 0);
    T1CON = 0x8000;
    while (!IFS0bits.T1IF) {
    }
    note(N_DONE, 0);
    T1CON = 0;
}

unsigned fw_delay(uint32_t cycles)
{
    t1_count = 0;
    IPC0bits.T1IP = 2;
    PR1 = 999;
    IEC0bits.T1IE = 1;
    T1CON = 0x8000;
    note(N_START, 0);
    __delay32(cycles);
    note(N_DONE, 0);
    T1CON = 0;
    IEC0bits.T1IE = 0;
    return t1_count;
}

/* ------------------------------------------------------------------ under a restart point */

static int initialised = 1234; /* fw_data: back to 1234 at every reset */
static int zeroed;             /* fw_bss: back to 0 */

int fw_wdt_main(void)
{
    fw_starts++;
    note(N_START, (long)RCON);
    if (fw_starts > 1)
        return 0;
    uint64_t end = NOW + PROTO_FCY_HZ / 1000u * 12u; /* 12 ms, past the watchdog */
    if (fw_how == 3) {
        Idle(); /* nothing enabled: only the watchdog can wake it */
        note(N_DONE, (long)RCON);
        return 0;
    }
    while (NOW < end) {
        (void)PORTB;
        if (fw_how == 2)
            ClrWdt();
    }
    note(N_DONE, (long)RCON);
    return 0;
}

int fw_reset_main(void)
{
    fw_starts++;
    note(N_VALUES, (long)initialised * 1000 + zeroed);
    note(N_START, (long)RCON);
    note(N_START, (long)TRISB);
    if (fw_starts > 1)
        return 0;
    initialised = 1;
    zeroed = 7;
    TRISB = 0;
    if (fw_how == 1)
        Reset();
    if (fw_how == 3) {
        IEC0bits.IC1IE = 1;
        IFS0bits.IC1IF = 1;
    }
    if (fw_how == 4) {
        volatile int zero = 0;
        note(N_VALUES, 100 / zero); /* never noted: the trap resets the device first */
    }
    while (NOW < HORIZON)
        Idle();
    return 0;
}
