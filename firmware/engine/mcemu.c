/*
 * The motor-controller emulator (mcemu.h; docs/engine.md, "Motor-controller emulators").
 *
 * One event loop per emulator: its timed inputs (pin edges from the master's nets, bytes of
 * the down wire at their ends), the 1 ms window starts of its wheel and the start of its next
 * reply byte are processed in time order up to the horizon the engine gives. At equal times
 * a pin edge comes first (a heartbeat at a window start is not a loss), then the window start
 * (counts sampled before a request of that instant reads them, as dsPID samples at its
 * heartbeat before its main loop answers), then a received byte, then a byte sent.
 */
#include "mcemu.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define NEVER UINT64_MAX
#define VERSION "mcemu 1.0.0 engine"
#define SPEED_LIMIT_MM_S 999 /* `W` is clipped as dsPID clips it */

enum { IN_PIN = 0, IN_BYTE = 1 };

/* The command table's lengths, from the catalogue: proto_dispatch() with no handlers checks a
 * packet exactly as dsPID's table does (unknown command, wrong length). */
#define LENGTH_ENTRY(name, letter, req_len, reply_len) {letter, req_len, NULL},
static const proto_command_t lengths[MC_COMMAND_COUNT] = {MC_COMMANDS(LENGTH_ENTRY)};

typedef char version_fits_a_packet[(sizeof(VERSION) - 1u <= PROTO_MAX_DATA) ? 1 : -1];

void mcemu_default_params(mcemu_params_t *p, uint32_t baud)
{
    memset(p, 0, sizeof *p);
    p->start_id = PROTO_STARTUP_ID;
    p->wait_for_cs = 1;
    p->baud = baud;
    p->latency_ns = 20000;
    p->accel_mm_s2 = 1000.0;
    p->decel_mm_s2 = 2500.0;
    p->mm_per_count = 0.005061455;
    p->wheel_diameter_mm = 58.0;
    p->current_offset_ma = 0.0;
    p->current_ma_per_mm_s = 1.0;
    p->hb_lost_ms = PROTO_HEARTBEAT_LOST_MS;
}

void mcemu_init(mcemu_t *m, const char *name, const mcemu_params_t *p, const mcemu_out_t *out)
{
    memset(m, 0, sizeof *m);
    snprintf(m->name, sizeof m->name, "%s", name);
    m->p = *p;
    m->out = *out;
    m->id = p->start_id;
    m->enabled = !p->wait_for_cs;
    m->speed_scale = 1.0;
    proto_rx_setup(&m->rx, m->rx_data, sizeof m->rx_data);
}

/* ------------------------------------------------------------------ small helpers */

static void note(mcemu_t *m, uint64_t t, const char *text)
{
    if (m->out.note != NULL)
        m->out.note(m->out.ctx, m, t, text);
}

static void latch(mcemu_t *m, int code)
{
    if (code < 0)
        m->status = (int16_t)code;
}

static uint64_t run_time(const mcemu_t *m, uint32_t k)
{
    /* Byte k of a back-to-back run starts k frames (10 bits each) after the run: one floor
     * per time, as host.c's line times, so no rounding accumulates from byte to byte. */
    return m->burst_t0 + (uint64_t)k * 10u * 1000000000u / m->p.baud;
}

static void set_driven(mcemu_t *m, uint64_t t)
{
    uint8_t d = m->enabled && m->level[MCEMU_IN_TXEN] && !m->mute;
    if (d == m->driven)
        return;
    m->driven = d;
    m->driven_since = t;
    if (m->out.drive != NULL)
        m->out.drive(m->out.ctx, m, t, d);
}

static int16_t round_i16(double v)
{
    double r = v >= 0.0 ? floor(v + 0.5) : -floor(-v + 0.5);
    return (int16_t)(r > 32767.0 ? 32767.0 : r < -32768.0 ? -32768.0 : r);
}

/* ------------------------------------------------------------------ inputs */

static void enqueue(mcemu_t *m, const mcemu_input_t *in)
{
    if (m->nqueue == MCEMU_QUEUE) {
        m->dropped_inputs++;
        return;
    }
    /* Sorted by (time, arrival): the master's pins arrive at their times while its bytes
     * arrive at their starts and are due at their ends, so arrivals are not in due order. */
    unsigned i = m->nqueue++;
    while (i > 0 && m->queue[i - 1].t > in->t) {
        m->queue[i] = m->queue[i - 1];
        i--;
    }
    m->queue[i] = *in;
    m->queue[i].seq = m->seq++;
}

void mcemu_pin(mcemu_t *m, unsigned input, uint64_t t, int level)
{
    if (input >= MCEMU_INPUTS)
        return;
    mcemu_input_t in = {.t = t, .kind = IN_PIN, .a = (uint8_t)input, .b = (uint8_t)(level != 0)};
    enqueue(m, &in);
}

void mcemu_byte(mcemu_t *m, uint64_t start, uint64_t done, uint8_t byte, uint8_t flags)
{
    (void)start; /* the receiver has the byte once its stop bit is in */
    mcemu_input_t in = {.t = done, .kind = IN_BYTE, .a = byte, .b = flags};
    enqueue(m, &in);
}

static void enable(mcemu_t *m, uint64_t t)
{
    /* dsPID's enable: counts reset, the command table on, the TX enable armed, the heartbeat
     * watchdog armed from now. */
    m->enabled = 1;
    m->counts = 0;
    m->last_hb = t;
    set_driven(m, t);
}

static void on_pin(mcemu_t *m, const mcemu_input_t *in)
{
    unsigned which = in->a;
    int rising = in->b && !m->level[which];
    m->level[which] = in->b;
    switch (which) {
    case MCEMU_IN_CS:
        if (rising && !m->enabled)
            enable(m, in->t);
        break;
    case MCEMU_IN_TXEN:
        set_driven(m, in->t);
        break;
    default:
        if (rising) {
            m->last_hb = in->t;
            if (m->hb_lost) {
                m->hb_lost = 0; /* the setpoint stays 0 until the next `W` */
                note(m, in->t, "heartbeat resumed");
            }
        }
        break;
    }
}

/* ------------------------------------------------------------------ replies */

static void reply(mcemu_t *m, uint64_t t, uint8_t cmd, const uint8_t *data, uint8_t n)
{
    if (m->mute)
        return;
    uint8_t out[PROTO_MAX_PACKET];
    uint8_t len = proto_encode(out, m->id, cmd, data, n);
    if (len == 0)
        return;
    if (m->corrupt_next) {
        m->corrupt_next--;
        m->replies_corrupted++;
        out[len - 1] = (uint8_t)(out[len - 1] + 1u);
    }
    if (m->tx_count + len > MCEMU_TX) {
        m->tx_overflow++;
        return;
    }
    uint64_t ready = t + m->p.latency_ns + m->delay_ns;
    for (uint8_t k = 0; k < len; k++) {
        unsigned at = (m->tx_head + m->tx_count++) % MCEMU_TX;
        m->tx[at].byte = out[k];
        m->tx[at].ready = ready;
    }
    m->replies++;
}

/* The counts of the last sampled windows, then the accumulator is reset (`A`, `P`). */
static int32_t take_counts(mcemu_t *m)
{
    int32_t c = m->counts;
    m->counts = 0;
    return c;
}

static int16_t current_ma(const mcemu_t *m)
{
    return round_i16(m->p.current_offset_ma + m->p.current_ma_per_mm_s * fabs(m->sampled_mm_s));
}

static int id_assignable(uint8_t id)
{
    for (const char *p = PROTO_ASSIGNABLE_IDS; *p != '\0'; p++)
        if ((uint8_t)*p == id)
            return 1;
    return 0;
}

/* 1 if the command has a reply (the catalogue's reply length is not 0). */
#define REPLY_CASE(name, letter, req_len, reply_len) case letter: return (reply_len) != 0;
static int has_reply(uint8_t cmd)
{
    switch (cmd) {
        MC_COMMANDS(REPLY_CASE)
    default:
        return 0;
    }
}

static void run_command(mcemu_t *m, uint64_t t, const proto_rx_t *pkt)
{
    uint8_t d[MC_READ_ALL_STATE_REPLY_LEN];
    if (m->drop_next && has_reply(pkt->cmd)) {
        /* A dropped reply is a request the controller never acted on: nothing is read or
         * reset (`A`'s counts stay for the next poll, as dsODO assumes of a timeout). */
        m->drop_next--;
        m->replies_dropped++;
        return;
    }
    m->requests++;
    switch (pkt->cmd) {
    case MC_SET_ID_CMD:
        /* both controllers hear the same `I` to '9': only the selected one takes it */
        if (m->level[MCEMU_IN_CS] && id_assignable(pkt->data[0]))
            m->id = pkt->data[0];
        break;
    case MC_SET_SPEED_CMD:
    case MC_SET_SPEED_NO_REARM_CMD: { /* no overload here: `S` is `W` */
        int v = proto_get_i16(pkt->data);
        v = v > SPEED_LIMIT_MM_S ? SPEED_LIMIT_MM_S : v < -SPEED_LIMIT_MM_S ? -SPEED_LIMIT_MM_S : v;
        m->target_mm_s = v;
        m->stopped = 0;
        break;
    }
    case MC_HALT_CMD:
        m->target_mm_s = 0.0;
        m->speed_mm_s = 0.0;
        m->stopped = 0;
        break;
    case MC_SET_GAINS_CMD:
        m->kp = proto_get_i16(pkt->data);
        m->ki = proto_get_i16(pkt->data + 2);
        m->kd = proto_get_i16(pkt->data + 4);
        break;
    case MC_SET_KVEL_CMD: {
        int32_t k = proto_get_i32(pkt->data);
        if (k > 0)
            m->kvel = k;
        break;
    }
    case MC_READ_COUNTS_CMD:
        proto_put_u32(d, (uint32_t)take_counts(m));
        reply(m, t, pkt->cmd, d, MC_READ_COUNTS_REPLY_LEN);
        break;
    case MC_READ_SPEED_CMD:
        proto_put_u16(d, (uint16_t)round_i16(m->sampled_mm_s));
        reply(m, t, pkt->cmd, d, MC_READ_SPEED_REPLY_LEN);
        break;
    case MC_READ_CURRENT_CMD:
        proto_put_u16(d, (uint16_t)current_ma(m));
        reply(m, t, pkt->cmd, d, MC_READ_CURRENT_REPLY_LEN);
        break;
    case MC_READ_ALL_CMD:
        proto_put_u16(d, (uint16_t)round_i16(m->sampled_mm_s));
        proto_put_u16(d + 2, (uint16_t)current_ma(m));
        proto_put_u32(d + 4, (uint32_t)take_counts(m));
        reply(m, t, pkt->cmd, d, MC_READ_ALL_REPLY_LEN);
        break;
    case MC_READ_ALL_STATE_CMD:
        proto_put_u16(d, (uint16_t)round_i16(m->sampled_mm_s));
        proto_put_u16(d + 2, (uint16_t)current_ma(m));
        proto_put_u32(d + 4, (uint32_t)take_counts(m));
        d[8] = (uint8_t)((m->status != ST_OK ? PROTO_MC_STATE_ERROR : 0u) |
                         (m->hb_lost ? PROTO_MC_STATE_HB_LOST : 0u) |
                         (m->stopped ? PROTO_MC_STATE_STOPPED : 0u));
        reply(m, t, pkt->cmd, d, MC_READ_ALL_STATE_REPLY_LEN);
        break;
    case MC_READ_VERSION_CMD:
        reply(m, t, pkt->cmd, (const uint8_t *)VERSION, (uint8_t)(sizeof VERSION - 1u));
        break;
    case MC_READ_STATUS_CMD:
        proto_put_u16(d, (uint16_t)m->status);
        m->status = ST_OK;
        reply(m, t, pkt->cmd, d, MC_READ_STATUS_REPLY_LEN);
        break;
    default:
        break;
    }
}

static void on_byte(mcemu_t *m, const mcemu_input_t *in)
{
    int r;
    if (in->b & (BUS_BYTE_COLLISION | BUS_BYTE_LATE_COLLISION))
        r = proto_rx_fault(&m->rx, ST_FRAMING);
    else
        r = proto_rx_byte(&m->rx, in->a);
    if (r != PROTO_RX_PACKET) {
        latch(m, r);
        return;
    }
    if (!proto_rx_for_node(&m->rx, m->id))
        return; /* framed and verified, for the other controller */
    r = proto_dispatch(lengths, MC_COMMAND_COUNT, &m->rx);
    if (r != ST_OK) {
        latch(m, r);
        return;
    }
    if (m->enabled)
        run_command(m, in->t, &m->rx);
}

/* ------------------------------------------------------------------ the wheel */

/* One step of dsPID's ramp (firmware/dspid/ramp.c) in mm/s: towards the target by at most
 * the acceleration step while |reference| rises, the deceleration step while it falls; a
 * reversal stops at 0 for this step. */
static double ramp_step(double ref, double target, double up, double down)
{
    if (ref > 0.0 && target < ref) {
        double stop_at = target > 0.0 ? target : 0.0;
        ref -= down;
        return ref < stop_at ? stop_at : ref;
    }
    if (ref < 0.0 && target > ref) {
        double stop_at = target < 0.0 ? target : 0.0;
        ref += down;
        return ref > stop_at ? stop_at : ref;
    }
    if (target > ref) {
        ref += up;
        return ref > target ? target : ref;
    }
    if (target < ref) {
        ref -= up;
        return ref < target ? target : ref;
    }
    return ref;
}

static void on_window(mcemu_t *m, uint64_t t)
{
    double window_s = MCEMU_WINDOW_NS * 1e-9;
    /* The window that just ended: its counts into the accumulator (the encoder sees the
     * nominal motion; the scale error is the truth's, below). */
    if (t > 0) {
        m->count_pos += m->window_speed_mm_s * window_s / m->p.mm_per_count;
        int64_t whole = (int64_t)floor(m->count_pos);
        m->counts = (int32_t)(m->counts + (whole - m->counts_total));
        m->counts_total = whole;
        m->sampled_mm_s = m->window_speed_mm_s;
    }
    int8_t r = proto_rx_tick(&m->rx); /* the receive timeout counts on the 1 ms tick */
    latch(m, r);
    if (m->enabled && m->p.hb_lost_ms != 0 && !m->hb_lost &&
        t - m->last_hb >= (uint64_t)m->p.hb_lost_ms * MCEMU_WINDOW_NS) {
        m->hb_lost = 1;
        m->hb_missed++;
        m->stopped = 1;
        m->target_mm_s = 0.0;
        m->speed_mm_s = 0.0;
        latch(m, ST_HEARTBEAT_LOST);
        note(m, t, "heartbeat lost: wheel stopped, status -40");
    }
    if (m->enabled && !m->hb_lost)
        m->speed_mm_s = ramp_step(m->speed_mm_s, m->target_mm_s,
                                  m->p.accel_mm_s2 * window_s, m->p.decel_mm_s2 * window_s);
    /* The wheel turns at the reference for the whole window: what the truth integrates now
     * and what the encoder counts at its end are the same motion (an `H` during the window
     * acts from the next one). */
    m->window_t = t;
    m->window_speed_mm_s = m->speed_mm_s;
    m->window_travel_mm = m->window_speed_mm_s * window_s * m->speed_scale;
    m->travel_mm += m->window_travel_mm;
    m->next_window = t + MCEMU_WINDOW_NS;
}

double mcemu_window_travel_mm(const mcemu_t *m, uint64_t window_start)
{
    return m->window_t == window_start && m->next_window > window_start ? m->window_travel_mm
                                                                         : 0.0;
}

/* ------------------------------------------------------------------ sending */

/* When the next reply byte starts, or NEVER: it must be ready, the wire ours, the previous
 * byte done, and never at or before the horizon (decided already). */
static uint64_t tx_time(const mcemu_t *m)
{
    if (m->tx_count == 0 || !m->driven)
        return NEVER;
    uint64_t t = m->tx[m->tx_head].ready;
    if (t < m->line_free)
        t = m->line_free;
    if (t < m->driven_since)
        t = m->driven_since;
    if (t < m->horizon)
        t = m->horizon;
    return t;
}

static void send_byte(mcemu_t *m, uint64_t t)
{
    uint8_t byte = m->tx[m->tx_head].byte;
    m->tx_head = (m->tx_head + 1) % MCEMU_TX;
    m->tx_count--;
    if (m->line_free != t || m->burst_k == 0) {
        m->burst_t0 = t; /* not back to back with the last byte: a new run */
        m->burst_k = 0;
    }
    bus_byte_t b = {.start = run_time(m, m->burst_k), .done = run_time(m, m->burst_k + 1),
                    .byte = byte, .baud = m->p.baud};
    m->burst_k++;
    m->line_free = b.done;
    if (m->out.byte != NULL)
        m->out.byte(m->out.ctx, m, &b);
}

/* ------------------------------------------------------------------ the loop */

void mcemu_advance(mcemu_t *m, uint64_t to)
{
    for (;;) {
        const mcemu_input_t *in = m->nqueue ? &m->queue[0] : NULL;
        uint64_t t_in = in ? in->t : NEVER;
        uint64_t t_win = m->next_window;
        uint64_t t_tx = tx_time(m);
        if (in && in->kind == IN_PIN && t_in <= t_win && t_in <= t_tx && t_in <= to) {
            mcemu_input_t x = *in;
            memmove(&m->queue[0], &m->queue[1], --m->nqueue * sizeof m->queue[0]);
            on_pin(m, &x);
        } else if (t_win <= t_in && t_win <= t_tx && t_win <= to) {
            on_window(m, t_win);
        } else if (in && t_in <= t_tx && t_in <= to) {
            mcemu_input_t x = *in;
            memmove(&m->queue[0], &m->queue[1], --m->nqueue * sizeof m->queue[0]);
            on_byte(m, &x);
        } else if (t_tx <= to) {
            send_byte(m, t_tx);
        } else {
            break;
        }
    }
    if (to > m->horizon)
        m->horizon = to;
}

/* ------------------------------------------------------------------ test hooks */

int mcemu_ctl(mcemu_t *m, uint64_t now, unsigned op, int64_t value, double real)
{
    switch (op) {
    case MCEMU_CTL_DELAY:
        if (value < 0)
            return -1;
        m->delay_ns = (uint64_t)value;
        return 0;
    case MCEMU_CTL_DROP:
        if (value < 0 || value > UINT32_MAX)
            return -1;
        m->drop_next = (uint32_t)value;
        return 0;
    case MCEMU_CTL_CORRUPT:
        if (value < 0 || value > UINT32_MAX)
            return -1;
        m->corrupt_next = (uint32_t)value;
        return 0;
    case MCEMU_CTL_SCALE:
        if (!isfinite(real) || real < 0.0)
            return -1;
        m->speed_scale = real; /* from the next window on */
        return 0;
    case MCEMU_CTL_MUTE:
        m->mute = value != 0;
        if (m->mute)
            m->tx_count = 0; /* what was waiting is never sent */
        set_driven(m, now);
        return 0;
    default:
        return -1;
    }
}
