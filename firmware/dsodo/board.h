/*
 * The dsNavCon supervisor board around its dsPIC30F3013 (seed, Table 2; docs/dsodo.md): which
 * pin does what, the clock, and the interrupt priorities. The only file that knows the wiring.
 */
#ifndef BOARD_H
#define BOARD_H

#include "proto_catalog.h"
#include "target.h"

/* 7.3728 MHz crystal, x16 PLL, 4 clocks per cycle; OC1 hands the crystal frequency on to both
 * motor controllers, so all three DSCs run on one clock. */
#define FCY_HZ PROTO_FCY_HZ

/* Outputs (LATB, so read-modify-write never picks up a pin level). */
#define CS1 LATBbits.LATB1        /* chip select of motor controller 1 (pin 3) */
#define TXEN1 LATBbits.LATB2      /* TX enable of motor controller 1 (pin 4) */
#define CS2 LATBbits.LATB3        /* chip select of motor controller 2 (pin 5) */
#define TXEN2 LATBbits.LATB4      /* TX enable of motor controller 2 (pin 6) */
#define HEARTBEAT_OUT LATBbits.LATB5 /* 1 ms pulse to both controllers' INT0 (pin 7) */
#define LED2_ERROR LATBbits.LATB6 /* red: status < 0 (pin 26) */
#define LED1_ALIVE LATBbits.LATB9 /* green: 200 ms on / 800 ms off once running (pin 23) */

/* Inputs. RB0 (pin 2) is free on the seed's board; dsODO reads an obstacle sensor there
 * (high = obstacle ahead), the higher-priority event that overrides the sequencer. */
#define OBSTACLE_PIN PORTBbits.RB0

/* Which motor controller drives which wheel (docs/dsodo.md): the one on chip select 1 gets
 * ID '1' and drives the right wheel, the one on chip select 2 gets ID '2', the left wheel. */
#define MC_RIGHT 0u
#define MC_LEFT 1u
#define MC_COUNT 2u

/*
 * Interrupt priorities (7 highest). Interrupts do not nest (INTCON1.NSTDIS = 1, main.c: the
 * stack holds main and one ISR, docs/dsodo.md "Memory budget"), so a priority decides which of
 * the pending ones runs next: the motor-controller bus first (a reply is 13 bytes back to back
 * and the FIFO holds 4), then the 1 ms timebase and the heartbeat pulse's end, then telemetry
 * reception, I2C, and transmission last (a late TX interrupt only delays a byte). Every ISR is
 * a few dozen instructions: one waits at most that long for another.
 */
#define IPL_MC_RX 6
#define IPL_TIMEBASE 5
#define IPL_PULSE 5
#define IPL_TELEMETRY_RX 4
#define IPL_I2C 4
#define IPL_MC_TX 3
#define IPL_TELEMETRY_TX 2

#endif /* BOARD_H */
