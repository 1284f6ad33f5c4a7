#include "timebase.h"

#include "i2c_slave.h"
#include "mc_bus.h"
#include "telemetry.h"

volatile uint16_t timebase_ticks;
uint32_t timebase_uptime_ms;
uint8_t idle_percent = 100;
wdt_gate_t timebase_wdt;

#define IDLE_WINDOW_MS 100u

static volatile uint8_t pulse_on;       /* the heartbeat pulse is high: TMR2 ends it */
static volatile uint16_t guard_cycles;  /* a guard is pending (0: none) */
static uint16_t busy_t0, busy_tick0;
static uint32_t busy_cycles;     /* in this window */
static uint16_t window_start;
static volatile uint8_t quiet_ms;       /* ticks left without a heartbeat pulse */

/* OC1 in simple-PWM mode on TMR3 with PR3 = 3: a period of 4 instruction cycles = 16 Fosc
 * clocks, i.e. the 7.3728 MHz crystal frequency again (seed: PWM_period = (PRx + 1) 4 TOSC
 * prescale), high for 2 of the 4 cycles: 50 %. The controllers run it through their x16 PLL. */
static void clock_out_init(void)
{
    T3CON = 0;
    TMR3 = 0;
    PR3 = 3;
    OC1CON = 0;
    OC1R = 2;
    OC1RS = 2;
    OC1CONbits.OCTSEL = 1;       /* TMR3 */
    OC1CONbits.OCM = 6;          /* PWM, fault pin disabled */
    T3CONbits.TON = 1;
}

void timebase_init(void)
{
    timebase_ticks = 0;
    wdt_gate_init(&timebase_wdt);
    quiet_ms = HEARTBEAT_QUIET_MS;
    HEARTBEAT_OUT = 0;
    TRISBbits.TRISB5 = 0;

    /* The one-shot: TMR2 started by whoever needs a delay, stopped by its period match. */
    pulse_on = 0;
    guard_cycles = 0;
    T2CON = 0;
    TMR2 = 0;
    PR2 = (uint16_t)HEARTBEAT_PULSE_CYCLES;
    IFS0bits.T2IF = 0;
    IPC1bits.T2IP = IPL_PULSE;
    IEC0bits.T2IE = 1;

    clock_out_init();

    T1CON = 0;
    T1CONbits.TCS = 0;           /* Fcy */
    T1CONbits.TCKPS = 0;         /* 1:1 */
    TMR1 = 0;
    PR1 = (uint16_t)(TIMEBASE_PERIOD_CYCLES - 1u);
    IFS0bits.T1IF = 0;
    IPC0bits.T1IP = IPL_TIMEBASE;
    IEC0bits.T1IE = 1;
    T1CONbits.TON = 1;
}

void timebase_checkin(void)
{
    wdt_gate_checkin(&timebase_wdt);
}

void timebase_busy_begin(void)
{
    busy_tick0 = timebase_ticks;
    busy_t0 = TMR1;
}

void timebase_busy_end(void)
{
    uint16_t t1 = TMR1;
    uint16_t ticks = (uint16_t)(timebase_ticks - busy_tick0);
    uint32_t window = (uint32_t)IDLE_WINDOW_MS * TIMEBASE_PERIOD_CYCLES;
    uint32_t idle;

    busy_cycles += (uint32_t)ticks * TIMEBASE_PERIOD_CYCLES + t1 - busy_t0;
    if ((uint16_t)(timebase_ticks - window_start) >= IDLE_WINDOW_MS) {
        window_start = timebase_ticks;
        idle = busy_cycles >= window ? 0u : (uint32_t)(100UL * (window - busy_cycles) / window);
        idle_percent = (uint8_t)idle;
        busy_cycles = 0;
    }
}

uint16_t timebase_since(uint16_t since)
{
    return (uint16_t)(timebase_ticks - since);
}

static void one_shot(uint16_t cycles)
{
    T2CONbits.TON = 0;
    TMR2 = 0;
    PR2 = cycles;
    IFS0bits.T2IF = 0;
    T2CONbits.TON = 1;
}

void timebase_guard(uint16_t cycles)
{
    IEC0bits.T2IE = 0;           /* TMR2 is shared with the TMR1 and TMR2 ISRs */
    guard_cycles = cycles;
    if (!pulse_on) {
        one_shot(cycles);
    }                            /* else: the pulse's end starts it */
    IEC0bits.T2IE = 1;
}

ISR(_T1Interrupt)
{
    IFS0bits.T1IF = 0;
    if (quiet_ms != 0) {
        quiet_ms--;              /* just after a reset: the controllers stop on their own */
    } else {
        HEARTBEAT_OUT = 1;       /* both controllers' INT0: rising edge = sample now */
        pulse_on = 1;            /* a running guard restarts after the pulse: only longer */
        one_shot((uint16_t)HEARTBEAT_PULSE_CYCLES);
    }
    if (wdt_gate_tick(&timebase_wdt)) {
        ClrWdt();                /* the main loop is alive, and so is this timebase */
    }
    timebase_ticks++;
    mc_bus_isr_tick();
    telemetry_isr_tick();
    i2c_slave_isr_tick();
}

ISR(_T2Interrupt)
{
    uint16_t g;
    IFS0bits.T2IF = 0;
    T2CONbits.TON = 0;
    if (pulse_on) {
        pulse_on = 0;
        HEARTBEAT_OUT = 0;
        if (guard_cycles != 0) {
            one_shot(guard_cycles);
        }
        return;
    }
    g = guard_cycles;
    guard_cycles = 0;
    if (g != 0) {
        mc_bus_isr_guard();
    }
}
