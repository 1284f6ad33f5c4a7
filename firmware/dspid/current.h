/*
 * Motor current from the ADC and the overload guard.
 *
 * Sense chain (board assumption, docs/dspid.md): the H-bridge's current-sense output
 * (LMD18200: 377 uA per A) into 2.65 kOhm gives CURRENT_SENSE_MV_PER_A = 1000 mV per A on AN1;
 * VREF+ (pin 2) is an external 4.096 V reference, so one 10-bit LSB is 4 mV = 4 mA and the
 * full scale 4096 mA. The ADC fills ADCBUF0..F with 16 samples; their sum (<= 16 * 1023, no
 * overflow in 16 bits) converts in one step without losing the two extra bits of the mean.
 *
 * Overload: over CURRENT_LIMIT_MA for longer than CURRENT_LIMIT_MS (checked on the 1 ms
 * timebase) trips once; the firmware then disables the H-bridge and latches
 * ST_CURRENT_OVERLOAD. A stalled Rino motor at full drive draws up to 6 A (12 V, 2 Ohm); a
 * brake from top speed along the deceleration ramp draws ~3 A for ~0.25 s. 2.5 A for 0.5 s
 * lets every start and brake through and still stops a stall inside the LMD18200's 6 A peak
 * rating.
 */
#ifndef CURRENT_H
#define CURRENT_H

#include <stdint.h>

#include "proto_catalog.h"

#define CURRENT_ADC_SAMPLES 16
#define CURRENT_ADC_BITS 10
#define CURRENT_VREF_MV 4096
#define CURRENT_SENSE_MV_PER_A 1000
#define CURRENT_FULL_SCALE_MA ((int32_t)CURRENT_VREF_MV * 1000 / CURRENT_SENSE_MV_PER_A)
/* The limits are the catalogue's (protocol/catalog.toml), which the host's oracle reads too. */
#define CURRENT_LIMIT_MA PROTO_MC_CURRENT_LIMIT_MA
#define CURRENT_LIMIT_MS PROTO_MC_CURRENT_LIMIT_MS

typedef struct {
    int16_t ma;         /* last mean */
    uint16_t over_ms;   /* consecutive 1 ms ticks over the limit */
    uint8_t overload;   /* latched until current_rearm() */
} current_t;

/* Zero current, no overload. */
void current_init(current_t *c);
/* Sum of the 16 buffer samples -> mean current in mA, rounded; stored and returned. */
int16_t current_from_adc_sum(current_t *c, uint16_t sum);
/* 1 ms tick of the guard. Returns 1 exactly once, on the tick the overload trips. */
uint8_t current_tick_1ms(current_t *c);
/* Clear a latched overload (a new 'W' command re-enables the bridge). */
void current_rearm(current_t *c);

#endif /* CURRENT_H */
