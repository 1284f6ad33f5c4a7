/*
 * Supervising the motor controllers (docs/dsodo.md "Supervising the controllers"): what dsODO
 * makes of the state bits each controller returns with its 10 ms poll (`G`, PROTO_MC_STATE_*)
 * and of the status an `e` reads from it. Pure logic, no registers: motors.c sends what it
 * decides and latches what it reports.
 *
 *   ERROR     a status is latched: read it with `e` (the code goes into dsODO's status).
 * Setpoints go with `S` (set_speed_no_rearm), which dsPID ignores while a trip is latched, so
 * no navigation setpoint re-arms one, however late dsODO learns of it; `W`, which re-arms,
 * goes only as the deliberate re-arm.
 *
 *   STOPPED   the controller stopped by itself (a heartbeat loss) and its speed reference is
 *             0: report -40, send its setpoint again (that `S` is the deliberate restart).
 *   HB_LOST   the heartbeat is still lost: report -40 at every poll; no setpoint to it (it
 *             would start the motor the instant the heartbeat is back) and 0 to the others (a
 *             pause: the robot does not drive on one wheel); once it is back, as STOPPED.
 *   OVERLOAD  a trip (or `e` returning -30 without the bit: someone else's `W` re-armed it):
 *             report -30 once, `H` to it (stops it if it was restarted; `H` does not re-arm),
 *             stop the robot, and no setpoint to it until sup_rearm() - a navigation command
 *             of the main board. Then one `W` goes; what the controller reports before that
 *             `W` reaches it is the old trip, ignored.
 */
#ifndef SUPERVISE_H
#define SUPERVISE_H

#include <stdint.h>

#include "proto_catalog.h"

/* sup_t.flags: dsODO's own view. */
#define SUP_TRIPPED 0x01u   /* an overload was reported: no setpoint until sup_rearm() */
#define SUP_HOLD 0x02u      /* the heartbeat is lost now: no setpoint, the others paused */
#define SUP_RESEND 0x04u    /* its speed reference is not the one sent: send it again */
#define SUP_REARMING 0x08u  /* re-armed, its re-arming `W` not sent yet */

/* What sup_on_state() / sup_on_status() ask the caller to do (bits). */
#define SUP_DO_READ_STATUS 0x01u /* send `e` to it */
#define SUP_DO_HALT 0x02u        /* send `H` to it */
#define SUP_DO_STOP_ROBOT 0x04u  /* stop the navigation and the sequencer */

typedef struct {
    uint8_t flags;
    uint8_t state;      /* the state bits of its last poll reply */
    uint8_t stops;      /* safety stops it reported (heartbeat losses), saturating at 255 */
    uint8_t trips;      /* overload trips it reported, saturating at 255 */
} sup_t;

void sup_init(sup_t *s);
/* A poll reply's state bits. *report: a status code for dsODO to latch, or ST_OK. */
uint8_t sup_on_state(sup_t *s, uint8_t state, int16_t *report);
/* The status an `e` returned (already latched by the caller). */
uint8_t sup_on_status(sup_t *s, int16_t code);
/* 1 if a setpoint may go to this controller. */
uint8_t sup_may_send(const sup_t *s);
/* 1 if its setpoint must go again even when unchanged. */
uint8_t sup_must_send(const sup_t *s);
/* 1 if its next setpoint is the re-arming `W` (else `S`, which never re-arms). */
uint8_t sup_rearming(const sup_t *s);
/* A setpoint (`S`, or the re-arming `W`) went to it. */
void sup_sent(sup_t *s);
/* 1 while this controller keeps the whole robot still (tripped, or its heartbeat lost). */
uint8_t sup_pausing(const sup_t *s);
/* The deliberate re-arm of a tripped controller: its next setpoint goes with `W`, once. */
void sup_rearm(sup_t *s);

/*
 * The watchdog's gate (timebase.c): the 1 ms TMR1 ISR clears the watchdog only when the main
 * loop has finished a pass since the last clear, so a main loop that hangs with interrupts
 * running ends in a watchdog reset. `alive` is set by the main loop, taken by the ISR.
 */
typedef struct {
    volatile uint8_t alive; /* a main-loop pass ended since the last clear */
    uint8_t since;          /* ticks since the last clear (saturating) */
    uint8_t longest;        /* the longest such run of ticks: a figure for docs and tests */
} wdt_gate_t;

void wdt_gate_init(wdt_gate_t *g);
/* Main loop, once per pass. */
void wdt_gate_checkin(wdt_gate_t *g);
/* TMR1 ISR, every tick: 1 if it must clear the watchdog now. */
uint8_t wdt_gate_tick(wdt_gate_t *g);

#endif /* SUPERVISE_H */
