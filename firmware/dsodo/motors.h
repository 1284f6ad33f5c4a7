/*
 * The two motor controllers as dsODO sees them (docs/dsodo.md "Bring-up", "The poll cycle"
 * and "Supervising the controllers"): bring-up (chip select, ID assignment from '9',
 * verification with `R`), then every 10 ms the `G` poll of both (speed, current, encoder
 * counts since the last read, and the controller's state bits, which supervise.c judges), and
 * the wheel speed setpoints the navigation computed.
 */
#ifndef MOTORS_H
#define MOTORS_H

#include <stdint.h>

#include "board.h"
#include "supervise.h"

#define MOTORS_BOOT_MS 100u       /* the controllers' own start-up before the first select */
#define MOTORS_SELECT_MS 2u       /* chip select held around the `I` packet */
#define MOTORS_RETRIES 3u
#define MOTORS_POLL_MS 10u        /* seed: "Every 10 ms, an All_Parameters_Ask function" */

enum motors_state {
    MOTORS_BOOT = 0,
    MOTORS_SELECT,   /* chip select up, waiting for the controller to notice */
    MOTORS_ASSIGN,   /* `I` sent, chip select held */
    MOTORS_VERIFY,   /* `R` to the new ID, waiting for the version */
    MOTORS_RUN,
    MOTORS_FAILED    /* a controller never answered: the robot does not move */
};

/* Widest members first: no padding on the dsPIC. */
typedef struct {
    int32_t counts;         /* encoder counts of the last `G` reply (since the previous one) */
    int16_t speed;          /* mm/s, last `G` reply */
    int16_t current;        /* mA */
    int16_t setpoint;       /* mm/s the navigation wants */
    int16_t sent;           /* mm/s last sent (`S`, or `W` to re-arm) */
    sup_t sup;              /* what its poll replies said of its safety stops */
    uint8_t id;             /* the ID assigned ('1', '2') */
    uint8_t ok;             /* verified with `R` */
    uint8_t fresh;          /* a `G` reply of this cycle is in */
    uint8_t sent_valid;
} motor_t;

extern motor_t motors[MC_COUNT];
extern uint8_t motors_state;
extern uint16_t motors_poll_overruns; /* a cycle whose polls were not answered in time */

void motors_init(void);
/* Main loop, once per 1 ms tick: bring-up steps, the 10 ms poll. */
void motors_tick(uint16_t now_ms);
/* 1 once per poll cycle when both `G` replies are in (counts then in motors[].counts). */
uint8_t motors_cycle_ready(void);
/* Wheel setpoints (mm/s); one goes to a controller (`S`, which never re-arms an overload trip)
 * when its setpoint changed or its own safety stop cleared it - never to a tripped controller,
 * and only 0 while one is tripped or has lost its heartbeat (supervise.h). */
void motors_set_speeds(int16_t right, int16_t left);
/* 1 once after a controller tripped: the main loop stops the navigation. */
uint8_t motors_take_stop(void);
/* A controller is tripped or without heartbeat now (LED2). */
uint8_t motors_fault(void);
/* The deliberate re-arm of tripped controllers (a navigation command of the main board): each
 * gets its next setpoint with `W`, which re-arms its overload guard. */
void motors_rearm(void);
/* Forward `K` or `L` to both controllers at once (broadcast ID) when the bus is free; a newer
 * one replaces one not yet sent. 0 for another command or length. */
uint8_t motors_broadcast(uint8_t cmd, const uint8_t *data, uint8_t n);

#endif /* MOTORS_H */
