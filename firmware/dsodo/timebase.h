/*
 * The supervisor's heartbeat (seed, "TMR1 generates a 1,000-Hz timing clock"): every 1 ms the
 * TMR1 interrupt clears the watchdog (only if the main loop finished a pass since the last
 * clear: docs/dsodo.md "Watchdog", where this departs from the seed), counts the time, raises
 * the RB5 pulse that makes both motor controllers sample their encoders and run their speed
 * PID, and flags the main loop. After a reset the pulse stays off for HEARTBEAT_QUIET_MS, so
 * controllers that kept running through a reset of the supervisor alone stop on their own
 * heartbeat-loss guard.
 * TMR2 is a one-shot for the short delays: the pulse's width, and the guard between two
 * motor controllers' TX enables (mc_bus.c); OC1 outputs the 7.3728 MHz clock of the motor
 * controllers.
 */
#ifndef TIMEBASE_H
#define TIMEBASE_H

#include <stdint.h>

#include "board.h"
#include "supervise.h"

#define TIMEBASE_PERIOD_CYCLES ((FCY_HZ + 500UL) / 1000UL)
#define HEARTBEAT_PULSE_CYCLES ((FCY_HZ * 20UL + 500000UL) / 1000000UL) /* 20 us */
#define HEARTBEAT_QUIET_MS (2u * PROTO_HEARTBEAT_LOST_MS) /* no pulse after a reset */
#define LED1_PERIOD_MS 1000u
#define LED1_ON_MS 200u

extern volatile uint16_t timebase_ticks; /* 1 ms ticks, free running; written by the ISR only */
extern uint32_t timebase_uptime_ms;      /* ticks the main loop has handled */
extern uint8_t idle_percent;             /* main loop asleep in Idle(), over the last 100 ms */
extern wdt_gate_t timebase_wdt;          /* the watchdog's gate; .longest for the debug link */

/* TMR1 at 1 kHz, the RB5 pulse on TMR2, the OC1 clock on TMR3. */
void timebase_init(void);
/* Call mc_bus_isr_guard() from the TMR2 ISR at least `cycles` from now (after the heartbeat
 * pulse if one is under way). */
void timebase_guard(uint16_t cycles);
/* Ticks since `since` (a previous timebase_ticks), wrap-safe. */
uint16_t timebase_since(uint16_t since);
/* The main loop finished a pass: the next tick may clear the watchdog. */
void timebase_checkin(void);
/* Around each main-loop pass: the time between them is idle (measured with TMR1). */
void timebase_busy_begin(void);
void timebase_busy_end(void);
ISR(_T1Interrupt);
ISR(_T2Interrupt);

#endif /* TIMEBASE_H */
