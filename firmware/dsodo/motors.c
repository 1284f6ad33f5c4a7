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
static uint8_t awaiting;          /* `A` replies outstanding in this cycle */
static uint8_t cycle_done;
static uint16_t last_poll;
static uint8_t stop_wanted;       /* a trip asks the main loop to stop the navigation */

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
        motors[i].timeouts = 0;
        sup_init(&motors[i].sup);
    }
    motors_state = MOTORS_BOOT;
    motors_poll_overruns = 0;
    line = 0;
    tries = 0;
    step_at = 0;
    awaiting = 0;
    cycle_done = 0;
    last_poll = 0;
    stop_wanted = 0;
}

static void select_line(uint16_t now_ms)
{
    mc_bus_select(line, 1);
    step_at = now_ms;
    motors_state = MOTORS_SELECT;
}

static void bring_up(uint16_t now_ms)
{
    uint8_t new_id;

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
            new_id = motors[line].id;
            (void)mc_bus_submit(MC_NO_REPLY, PROTO_STARTUP_ID, MC_SET_ID_CMD, &new_id, 1);
            step_at = now_ms;
            motors_state = MOTORS_ASSIGN;
        }
        break;
    case MOTORS_ASSIGN:
        if (mc_bus_idle() && (uint16_t)(now_ms - step_at) >= MOTORS_SELECT_MS) {
            mc_bus_select(line, 0);
            mc_bus_set_id(line, motors[line].id);
            (void)mc_bus_submit(MC_LINE(line), motors[line].id, MC_READ_VERSION_CMD, 0, 0);
            motors_state = MOTORS_VERIFY;
        }
        break;
    default:
        break;
    }
}

/* Do what supervise.c decided for one controller. */
static void supervise(uint8_t which, uint8_t act, int16_t report)
{
    motor_t *m = &motors[which];
    if (report != ST_OK) {
        proto_status_set(&odo_status, report);
    }
    if (act & SUP_DO_HALT) {
        /* `H` stops it without re-arming it, in case a `W` from elsewhere restarted it */
        if (mc_bus_submit(MC_NO_REPLY, m->id, MC_HALT_CMD, 0, 0)) {
            m->sent = 0;
            m->sent_valid = 1;
        }
    }
    if (act & SUP_DO_READ_STATUS) {
        (void)mc_bus_submit(MC_LINE(which), m->id, MC_READ_STATUS_CMD, 0, 0);
    }
    if (act & SUP_DO_STOP_ROBOT) {
        stop_wanted = 1;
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
            cycle_done = 1;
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
    motors[which].timeouts++;
    if (cmd == MC_READ_VERSION_CMD && motors_state == MOTORS_VERIFY) {
        if (++tries >= MOTORS_RETRIES) {
            motors_state = MOTORS_FAILED;
        } else {
            select_line(timebase_ticks);
        }
    } else if (cmd == MC_READ_ALL_STATE_CMD && awaiting != 0) {
        /* the counts stay in the controller's accumulator: the next poll collects them */
        if (--awaiting == 0) {
            cycle_done = 1;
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

/* A setpoint when it changed or the controller's own stop cleared it: `S`, which never
 * re-arms an overload trip, or `W` once as the deliberate re-arm; none to a tripped controller
 * or one without heartbeat, and 0 to the others meanwhile. */
static void send_setpoints(void)
{
    uint8_t i;
    uint8_t cmd;
    uint8_t data[MC_SET_SPEED_REQ_LEN];
    uint8_t paused = motors_fault();
    for (i = 0; i < MC_COUNT; i++) {
        motor_t *m = &motors[i];
        int16_t want = paused ? 0 : m->setpoint;
        if (!sup_may_send(&m->sup)) {
            continue;
        }
        if (!m->sent_valid || m->sent != want || sup_must_send(&m->sup)) {
            proto_put_u16(data, (uint16_t)want);
            cmd = sup_rearming(&m->sup) ? MC_SET_SPEED_CMD : MC_SET_SPEED_NO_REARM_CMD;
            if (mc_bus_submit(MC_NO_REPLY, m->id, cmd, data, sizeof data)) {
                m->sent = want;
                m->sent_valid = 1;
                sup_sent(&m->sup);
            }
        }
    }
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
        if (awaiting != 0) {
            motors_poll_overruns++;   /* the bus is behind: skip this poll */
            return;
        }
        /* one broadcast `G`, answered by each controller in turn: counts of one instant */
        for (i = 0; i < MC_COUNT; i++) {
            motors[i].fresh = 0;
        }
        if (mc_bus_submit(MC_BOTH, PROTO_BROADCAST_ID, MC_READ_ALL_STATE_CMD, 0, 0)) {
            awaiting = MC_COUNT;
        }
    }
}

uint8_t motors_cycle_ready(void)
{
    if (!cycle_done) {
        return 0;
    }
    cycle_done = 0;
    return 1;
}

void motors_set_speeds(int16_t right, int16_t left)
{
    motors[MC_RIGHT].setpoint = right;
    motors[MC_LEFT].setpoint = left;
    if (motors_state == MOTORS_RUN) {
        send_setpoints();
    }
}

uint8_t motors_take_stop(void)
{
    if (!stop_wanted) {
        return 0;
    }
    stop_wanted = 0;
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
    return mc_bus_submit(MC_NO_REPLY, PROTO_BROADCAST_ID, cmd, data, n);
}
