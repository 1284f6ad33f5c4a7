/*
 * The motor controller's state machine, run from the main loop: start-up enable, the 1 ms
 * control step (ramp -> PID -> PWM), and the two safety stops.
 *
 *   running  = enabled && !heartbeat_lost && !overload
 *   stopped  : PWM at 50 %, H-bridge off, setpoint, ramp and PID cleared
 *
 * Heartbeat lost (no INT0 for PROTO_HEARTBEAT_LOST_MS whole TMR1 ticks): stop, latch
 * ST_HEARTBEAT_LOST, count it. The first heartbeat after that re-enables the bridge with the
 * motor still at setpoint 0: the supervisor has to send a new 'W', since whatever it last
 * asked for is stale by then.
 * Overload (current.h): stop, latch ST_CURRENT_OVERLOAD; the bridge stays off until the next
 * 'W' re-arms it ('S', the same setpoint without the re-arm, is ignored meanwhile).
 * Either stop sets `stopped` (the speed reference is 0, whatever the supervisor last sent)
 * until the next 'W', 'S' or 'H'; the supervisor's poll `G` reports it with the other state bits
 * (control_state()), so it knows when to send its setpoint again.
 */
#ifndef CONTROL_H
#define CONTROL_H

#include <stdint.h>

#include "current.h"
#include "pid.h"
#include "ramp.h"

/*
 * The PID sees the speed error amplified by 2^CONTROL_ERROR_SHIFT (saturated, so to +-128
 * mm/s): Q15 gains stop below 1.0, and at the 1024 mm/s scale that +-999 mm/s references need,
 * the Rino plant's gain is only ~0.6 (607 mm/s at full drive), too weak a loop to follow the
 * ramp. PID() is given the amplified error as its reference and 0 as its measurement, so its
 * own arithmetic (and the anti-wind-up of a saturated output) is untouched.
 */
#define CONTROL_ERROR_SHIFT 3

/* Default speed-PID gains, K x 10000 as the 'K' command carries them (the catalogue's
 * mc_k?_default, so a host can put them back); tuned on the fixtures/plants models: the seed's
 * 50 -> 300 -> 50 mm/s step follows both ramps with a few percent overshoot. */
#define CONTROL_KP_DEFAULT PROTO_MC_KP_DEFAULT
#define CONTROL_KI_DEFAULT PROTO_MC_KI_DEFAULT
#define CONTROL_KD_DEFAULT PROTO_MC_KD_DEFAULT

typedef struct {
    volatile uint8_t enabled;     /* left start-up (CN5 seen asserted) */
    uint8_t heartbeat_lost;
    uint16_t heartbeat_missed;    /* how many times the heartbeat was lost */
    uint8_t stopped;              /* a safety stop since the last 'W' / 'H' */
    int16_t speed_ref_mm_s;       /* the 'W' setpoint */
    int16_t ramp_ref_mm_s;        /* the ramp's reference, what the PID follows */
    q15_t kp, ki, kd;             /* the gains in Q15 */
    ramp_t ramp;
    pid_ctl_t pid;
    current_t current;
} control_t;

extern control_t control;

/* Defaults: gains, Kvel, everything stopped. Before the peripherals start. */
void control_init(void);
/* Leave start-up: H-bridge on at 50 %, TX may follow INT1, counts start from zero. */
void control_enable(void);
/* Everything the main loop owes the interrupt flags (heartbeat, timebase, ADC). */
void control_service(void);

/* The state bits of the `G` reply (PROTO_MC_STATE_*). */
uint8_t control_state(void);

/* Command hooks. */
void control_set_speed(int16_t mm_s);
/* 'S': as 'W', but ignored while an overload is latched (it never re-arms the guard). */
void control_set_speed_no_rearm(int16_t mm_s);
void control_halt(void);
void control_set_gains(int16_t kp_k10000, int16_t ki_k10000, int16_t kd_k10000);

#endif /* CONTROL_H */
