/*
 * Wheel speed from input capture (seed; Microchip AN545): IC2 captures the free-running TMR2 on
 * every rising edge of encoder channel A (= every 4 QEI counts). The period is the difference
 * of two captures; when TMR2 wrapped in between (T2IF), 0xFFFF - prev is added to the new
 * capture, as in the seed. Each period is added with the sign of QEICON.UPDN, so the sum of a
 * 1 ms window is the algebraic "time per distance" and the mean speed is Kvel / mean period.
 *
 * Two halves: the capture side runs in the IC2 ISR, the window side in the 1 ms heartbeat ISR;
 * the firmware gives both the same interrupt priority so neither interrupts the other.
 *
 * TMR2 runs at Fcy/8 = 3.6864 MHz (271.3 ns). One TMR2 wrap is 17.78 ms; with the no-edge
 * timeout below it, a capture pair never spans two wraps, so every period is unambiguous.
 */
#ifndef SPEED_H
#define SPEED_H

#include <stdint.h>

#include "proto_catalog.h"

#define SPEED_TMR2_PRESCALE 8
#define SPEED_TMR2_HZ (PROTO_FCY_HZ / SPEED_TMR2_PRESCALE)
#define SPEED_COUNTS_PER_PERIOD 4           /* IC on QEA rising edges, QEI in 4x mode */
/* The Rino wheel: pi x 58 mm / (300 cpr x 4 x 30:1) = 0.005061455 mm per count, in picometres
 * (docs/dspid.md "Speed"; the Python side: hil/odometry.py mm_per_count, checked against it). */
#define SPEED_RINO_PM_PER_COUNT 5061455LL
/* mm/s = Kvel / period[TMR2 ticks]: Kvel = mm per period * TMR2 ticks per second = 74634,
 * the catalogue's mc_kvel_default (what 'L' puts back); checked here against the geometry. */
#define SPEED_KVEL_GEOMETRY ((int32_t)((SPEED_COUNTS_PER_PERIOD * SPEED_RINO_PM_PER_COUNT * \
                                        (long long)SPEED_TMR2_HZ + 500000000LL) / 1000000000LL))
#define SPEED_KVEL_DEFAULT ((int32_t)PROTO_MC_KVEL_DEFAULT)
/* XC16 compiles as gnu99 (no _Static_assert); checked on the host's C11. */
#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L && !defined(__XC16__) && \
    !defined(__C30__)
_Static_assert(SPEED_KVEL_GEOMETRY == SPEED_KVEL_DEFAULT,
               "the catalogue's mc_kvel_default is not the Rino wheel's Kvel");
#endif
/* Windows without an edge before the wheel reads 0: < one TMR2 wrap (17.78 ms); the slowest
 * speed still measured is Kvel / (16 ms * 3686.4 ticks/ms), about 1.3 mm/s. */
#define SPEED_TIMEOUT_MS 16

/* The samples of one 1 ms window. */
typedef struct {
    int32_t sum;     /* algebraic sum of the periods (the seed's IcPeriod), TMR2 ticks */
    uint16_t n;      /* number of periods in it */
    uint16_t edges;  /* captures in it (a first edge after a restart gives no period) */
} speed_window_t;

/* IC2 side. */
typedef struct {
    uint16_t prev;        /* previous capture */
    uint8_t prev_valid;   /* 0 after start-up or a timeout: the next capture only sets prev */
    speed_window_t win;
} speed_capture_t;

/* 1 ms side. */
typedef struct {
    int32_t kvel;         /* speed constant, 'L' */
    uint8_t idle_ms;      /* consecutive windows without an edge */
    int16_t mm_s;         /* last mean speed */
} speed_meter_t;

/* Forget the previous capture and the open window. */
void speed_capture_init(speed_capture_t *c);
/* One IC2 capture. t2if: TMR2 wrapped since the flag was last cleared; forward: QEICON.UPDN.
 * Returns 1 if the wrap was accounted to this period (the caller then clears T2IF). A wrap is
 * taken only when the capture is below prev, so a T2IF set just after the edge was latched
 * (ISR latency across the wrap) stays pending for the next period instead of adding 0xFFFF. */
uint8_t speed_capture(speed_capture_t *c, uint16_t cap, uint8_t t2if, uint8_t forward);
/* Hand over the window of the last 1 ms and open a new one. */
speed_window_t speed_window_take(speed_capture_t *c);

/* Kvel and zero speed. */
void speed_meter_init(speed_meter_t *m, int32_t kvel);
/* Mean speed of a window, mm/s (saturated to int16). A window without periods keeps the
 * previous speed; after SPEED_TIMEOUT_MS windows in a row without an edge the speed is 0 and
 * *restart is set once: the caller must speed_capture_init() so a stale prev is never used. */
int16_t speed_meter_update(speed_meter_t *m, speed_window_t w, uint8_t *restart);

#endif /* SPEED_H */
