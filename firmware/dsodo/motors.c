#include "motors.h"

#include "commands.h"
#include "mc_bus.h"
#include "timebase.h"

motor_t motors[MC_COUNT];
uint8_t motors_state;
uint16_t motors_poll_overruns;

static uint8_t line;              /* the controller being brought up */
static uint8_t tries;
static uint16_t step_at;          /* when the current bring-up step started (ms) */
static uint8_t awaiting;          /* `G` replies outstanding in this cycle */
static uint16_t last_poll;

/* What the bus is to send next (motors_next_request makes the requests from these: the bus
 * keeps no queue of them, docs/dsodo.md "Memory budget"). */
enum { BRING_NONE = 0, BRING_ID, BRING_VERIFY };
static uint8_t bring_req;         /* the bring-up step's request, not yet handed out */
/* Each a bit of one byte (RAM is short: docs/dsodo.md "Memory budget"; all of it belongs to
 * the main loop). Per controller, from its MC_LINE() bit: */
static uint8_t due;
#define DUE_HALT(i) ((uint8_t)(MC_LINE(i) << 0))     /* an `H` the supervision asked for */
#define DUE_STATUS(i) ((uint8_t)(MC_LINE(i) << 2))   /* an `e` the supervision asked for */
#define DUE_SETPOINT(i) ((uint8_t)(MC_LINE(i) << 4)) /* a setpoint (`S`, or `W` to re-arm) */
#define DUE_FWD_K 0x40u                  /* a K to forward to both controllers */
#define DUE_FWD_L 0x80u                  /* an L to forward to both controllers */
static uint8_t events;
#define EV_POLL 0x01u                    /* the broadcast `G` of this cycle, not yet handed out */
#define EV_CYCLE 0x02u                   /* both `G` replies of a cycle are in */
#define EV_STOP 0x04u                    /* a trip asks the main loop to stop the navigation */

#define SET(v, bits) ((v) = (uint8_t)((v) | (bits)))
#define CLEAR(v, bits) ((v) = (uint8_t)((v) & (uint8_t)~(bits)))
static uint8_t fwd_k[MC_SET_GAINS_REQ_LEN];
static uint8_t fwd_l[MC_SET_KVEL_REQ_LEN];

static const uint8_t assigned_id[MC_COUNT] = {'1', '2'};

void motors_init(void)
{
    uint8_t i;
    for (i = 0; i < MC_COUNT; i++) {
        motors[i].id = assigned_id[i];
        motors[i].ok = 0;
        motors[i].speed = 0;
        motors[i].current = 0;
        motors[i].counts = 0;
        motors[i].fresh = 0;
        motors[i].setpoint = 0;
        motors[i].sent = 0;
        motors[i].sent_valid = 0;
        sup_init(&motors[i].sup);
    }
    motors_state = MOTORS_BOOT;
    motors_poll_overruns = 0;
    line = 0;
    tries = 0;
    step_at = 0;
    awaiting = 0;
    last_poll = 0;
    bring_req = BRING_NONE;
    due = 0;
    events = 0;
}

static void select_line(uint16_t now_ms)
{
    mc_bus_select(line, 1);
    step_at = now_ms;
    motors_state = MOTORS_SELECT;
}

static void bring_up(uint16_t now_ms)
{
    switch (motors_state) {
    case MOTORS_BOOT:
        if (now_ms >= MOTORS_BOOT_MS) {
            select_line(now_ms);
        }
        break;
    case MOTORS_SELECT:
        /* the controller's CN interrupt has seen the select: both still answer to '9', only
         * the selected one takes the new ID */
        if ((uint16_t)(now_ms - step_at) >= MOTORS_SELECT_MS) {
            bring_req = BRING_ID;
            step_at = now_ms;
            motors_state = MOTORS_ASSIGN;
        }
        break;
    case MOTORS_ASSIGN:
        /* the `I` is out (handed to the bus, its bytes sent) */
        if (bring_req == BRING_NONE && mc_bus_idle() &&
            (uint16_t)(now_ms - step_at) >= MOTORS_SELECT_MS) {
            mc_bus_select(line, 0);
            mc_bus_set_id(line, motors[line].id);
            bring_req = BRING_VERIFY;
            motors_state = MOTORS_VERIFY;
        }
        break;
    default:
        break;
    }
}

/* Do what supervise.c decided for one controller (the `H` and `e` go when the bus is free,
 * before anything else but the bring-up: motors_next_request). */
static void supervise(uint8_t which, uint8_t act, int16_t report)
{
    if (report != ST_OK) {
        proto_status_set(&odo_status, report);
    }
    if (act & SUP_DO_HALT) {
        /* `H` stops it without re-arming it, in case a `W` from elsewhere restarted it */
        SET(due, DUE_HALT(which));
    }
    if (act & SUP_DO_READ_STATUS) {
        SET(due, DUE_STATUS(which));
    }
    if (act & SUP_DO_STOP_ROBOT) {
        SET(events, EV_STOP);
    }
}

void motors_on_reply(uint8_t which, const proto_rx_t *pkt)
{
    motor_t *m;
    int16_t report;
    int16_t code;
    uint8_t act;
    if (which >= MC_COUNT) {
        return;
    }
    m = &motors[which];
    if (pkt->cmd == MC_READ_VERSION_CMD && motors_state == MOTORS_VERIFY && which == line) {
        m->ok = 1;
        tries = 0;
        if (++line < MC_COUNT) {
            select_line(timebase_ticks);
        } else {
            motors_state = MOTORS_RUN;
        }
    } else if (pkt->cmd == MC_READ_ALL_STATE_CMD && pkt->n == MC_READ_ALL_STATE_REPLY_LEN) {
        m->speed = proto_get_i16(pkt->data);
        m->current = proto_get_i16(pkt->data + 2);
        m->counts = proto_get_i32(pkt->data + 4);
        m->fresh = 1;
        act = sup_on_state(&m->sup, pkt->data[8], &report);
        supervise(which, act, report);
        if (awaiting != 0 && --awaiting == 0) {
            SET(events, EV_CYCLE);
        }
    } else if (pkt->cmd == MC_READ_STATUS_CMD && pkt->n == MC_READ_STATUS_REPLY_LEN) {
        code = proto_get_i16(pkt->data);
        if (code < 0) {
            proto_status_set(&odo_status, code); /* the controller's code, as is */
        }
        supervise(which, sup_on_status(&m->sup, code), ST_OK);
    }
}

void motors_on_timeout(uint8_t which, uint8_t cmd)
{
    if (which >= MC_COUNT) {
        return;
    }
    if (cmd == MC_READ_VERSION_CMD && motors_state == MOTORS_VERIFY) {
        if (++tries >= MOTORS_RETRIES) {
            motors_state = MOTORS_FAILED;
        } else {
            select_line(timebase_ticks);
        }
    } else if (cmd == MC_READ_ALL_STATE_CMD && awaiting != 0) {
        /* the counts stay in the controller's accumulator: the next poll collects them */
        if (--awaiting == 0) {
            SET(events, EV_CYCLE);
        }
    }
}

uint8_t motors_fault(void)
{
    uint8_t i;
    for (i = 0; i < MC_COUNT; i++) {
        if (sup_pausing(&motors[i].sup)) {
            return 1;
        }
    }
    return 0;
}

/* The setpoint a controller is to get now: its own, or 0 while any is tripped or without
 * heartbeat. */
static int16_t wanted(const motor_t *m)
{
    return motors_fault() ? 0 : m->setpoint;
}

/* A setpoint when it changed or the controller's own stop cleared it: `S`, which never
 * re-arms an overload trip, or `W` once as the deliberate re-arm; none to a tripped controller
 * or one without heartbeat, and 0 to the others meanwhile. Marked due here, made when the bus
 * is free (setpoint_request), from what holds then. */
static void mark_setpoints(void)
{
    uint8_t i;
    for (i = 0; i < MC_COUNT; i++) {
        motor_t *m = &motors[i];
        if (!sup_may_send(&m->sup)) {
            continue;
        }
        if (!m->sent_valid || m->sent != wanted(m) || sup_must_send(&m->sup)) {
            SET(due, DUE_SETPOINT(i));
        }
    }
}

static uint8_t setpoint_request(mc_request_t *r)
{
    uint8_t i;
    for (i = 0; i < MC_COUNT; i++) {
        motor_t *m = &motors[i];
        int16_t want;
        if (!(due & DUE_SETPOINT(i))) {
            continue;
        }
        CLEAR(due, DUE_SETPOINT(i));
        if (!sup_may_send(&m->sup)) {
            continue;            /* tripped or without heartbeat since it was marked */
        }
        want = wanted(m);
        r->answer = MC_NO_REPLY;
        r->id = m->id;
        r->cmd = sup_rearming(&m->sup) ? MC_SET_SPEED_CMD : MC_SET_SPEED_NO_REARM_CMD;
        r->n = MC_SET_SPEED_REQ_LEN;
        proto_put_u16(r->data, (uint16_t)want);
        m->sent = want;
        m->sent_valid = 1;
        sup_sent(&m->sup);
        return 1;
    }
    return 0;
}

/* A request of one controller that the supervision asked for (`H` or `e`). */
static uint8_t supervision_request(mc_request_t *r)
{
    uint8_t i;
    for (i = 0; i < MC_COUNT; i++) {
        motor_t *m = &motors[i];
        r->id = m->id;
        if (due & DUE_HALT(i)) {
            CLEAR(due, DUE_HALT(i));
            r->answer = MC_NO_REPLY;
            r->cmd = MC_HALT_CMD;
            m->sent = 0;
            m->sent_valid = 1;
            return 1;
        }
        if (due & DUE_STATUS(i)) {
            CLEAR(due, DUE_STATUS(i));
            r->answer = MC_LINE(i);
            r->cmd = MC_READ_STATUS_CMD;
            return 1;
        }
    }
    return 0;
}

/* A K or L to both controllers (broadcast ID, no reply). */
static uint8_t forward_request(mc_request_t *r)
{
    const uint8_t *data;
    uint8_t i;

    r->answer = MC_NO_REPLY;
    r->id = PROTO_BROADCAST_ID;
    if (due & DUE_FWD_K) {
        CLEAR(due, DUE_FWD_K);
        r->cmd = MC_SET_GAINS_CMD;
        r->n = MC_SET_GAINS_REQ_LEN;
        data = fwd_k;
    } else if (due & DUE_FWD_L) {
        CLEAR(due, DUE_FWD_L);
        r->cmd = MC_SET_KVEL_CMD;
        r->n = MC_SET_KVEL_REQ_LEN;
        data = fwd_l;
    } else {
        return 0;
    }
    for (i = 0; i < r->n; i++) {
        r->data[i] = data[i];
    }
    return 1;
}

uint8_t motors_next_request(mc_request_t *r)
{
    r->n = 0;
    if (bring_req == BRING_ID) {
        /* both controllers still answer to '9': only the selected one takes it */
        bring_req = BRING_NONE;
        r->answer = MC_NO_REPLY;
        r->id = PROTO_STARTUP_ID;
        r->cmd = MC_SET_ID_CMD;
        r->n = MC_SET_ID_REQ_LEN;
        r->data[0] = motors[line].id;
        return 1;
    }
    if (bring_req == BRING_VERIFY) {
        bring_req = BRING_NONE;
        r->answer = MC_LINE(line);
        r->id = motors[line].id;
        r->cmd = MC_READ_VERSION_CMD;
        return 1;
    }
    if (supervision_request(r)) {
        return 1;
    }
    /* before the poll: a setpoint due is a wheel that must change now, or a controller the
     * supervision found stopped (a poll cycle later costs the robot 6 ms of standing still) */
    if (motors_state == MOTORS_RUN && setpoint_request(r)) {
        return 1;
    }
    if (events & EV_POLL) {
        /* one broadcast `G`, answered by each controller in turn: counts of one instant */
        CLEAR(events, EV_POLL);
        awaiting = MC_COUNT;
        r->answer = MC_BOTH;
        r->id = PROTO_BROADCAST_ID;
        r->cmd = MC_READ_ALL_STATE_CMD;
        return 1;
    }
    return forward_request(r);
}

void motors_tick(uint16_t now_ms)
{
    uint8_t i;

    if (motors_state != MOTORS_RUN) {
        bring_up(now_ms);
        return;
    }
    if ((uint16_t)(now_ms - last_poll) >= MOTORS_POLL_MS) {
        last_poll = now_ms;
        if (awaiting != 0 || (events & EV_POLL)) {
            motors_poll_overruns++;   /* the bus is behind: skip this poll */
            return;
        }
        for (i = 0; i < MC_COUNT; i++) {
            motors[i].fresh = 0;
        }
        SET(events, EV_POLL);        /* the bus sends it as soon as it is free */
    }
}

uint8_t motors_cycle_ready(void)
{
    if (!(events & EV_CYCLE)) {
        return 0;
    }
    CLEAR(events, EV_CYCLE);
    return 1;
}

void motors_set_speeds(int16_t right, int16_t left)
{
    motors[MC_RIGHT].setpoint = right;
    motors[MC_LEFT].setpoint = left;
    if (motors_state == MOTORS_RUN) {
        mark_setpoints();
    }
}

uint8_t motors_take_stop(void)
{
    if (!(events & EV_STOP)) {
        return 0;
    }
    CLEAR(events, EV_STOP);
    return 1;
}

void motors_rearm(void)
{
    uint8_t i;
    for (i = 0; i < MC_COUNT; i++) {
        sup_rearm(&motors[i].sup);
    }
}

uint8_t motors_broadcast(uint8_t cmd, const uint8_t *data, uint8_t n)
{
    uint8_t *slot;
    uint8_t i;

    if (cmd == MC_SET_GAINS_CMD && n == MC_SET_GAINS_REQ_LEN) {
        slot = fwd_k;
        SET(due, DUE_FWD_K);
    } else if (cmd == MC_SET_KVEL_CMD && n == MC_SET_KVEL_REQ_LEN) {
        slot = fwd_l;
        SET(due, DUE_FWD_L);
    } else {
        return 0;
    }
    /* one waiting K (or L) at most: a newer one replaces it, the controllers get the last */
    for (i = 0; i < n; i++) {
        slot[i] = data[i];
    }
    return 1;
}
