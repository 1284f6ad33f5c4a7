#include "elink.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "realtime.h"
#include "vmcu.h"

/* ------------------------------------------------------------------ reading payloads */

typedef struct {
    const uint8_t *p;
    size_t n;
    int bad;
} rd_t;

static uint64_t rd_le(rd_t *r, unsigned k)
{
    if (r->n < k) {
        r->bad = 1;
        r->n = 0;
        return 0;
    }
    uint64_t v = 0;
    for (unsigned i = 0; i < k; i++)
        v |= (uint64_t)r->p[i] << (8 * i);
    r->p += k;
    r->n -= k;
    return v;
}

static double rd_f64(rd_t *r)
{
    uint64_t v = rd_le(r, 8);
    double d;
    memcpy(&d, &v, 8);
    return d;
}

/* A length-prefixed (u8) name into buf. */
static const char *rd_name(rd_t *r, char *buf, size_t cap)
{
    size_t len = (size_t)rd_le(r, 1);
    if (r->bad || len > r->n || len >= cap) {
        r->bad = 1;
        buf[0] = '\0';
        return buf;
    }
    memcpy(buf, r->p, len);
    buf[len] = '\0';
    r->p += len;
    r->n -= len;
    return buf;
}

/* The rest of the payload as a string. */
static const char *rd_rest(rd_t *r, char *buf, size_t cap)
{
    size_t len = r->n < cap - 1 ? r->n : cap - 1;
    memcpy(buf, r->p, len);
    buf[len] = '\0';
    r->p += r->n;
    r->n = 0;
    return buf;
}

/* ------------------------------------------------------------------ output */

static out_buf_t wire; /* frames waiting to go to stdout */

static void flush_wire(void)
{
    size_t off = 0;
    while (off < wire.len) {
        ssize_t n = write(STDOUT_FILENO, wire.buf + off, wire.len - off);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            exit(0); /* the harness is gone */
        off += (size_t)n;
    }
    wire.len = 0;
}

static void error(engine_t *e, uint8_t code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static void error(engine_t *e, uint8_t code, const char *fmt, ...)
{
    char text[300];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(text + 1, sizeof text - 1, fmt, ap);
    va_end(ap);
    text[0] = (char)code;
    size_t len = 1 + (n < 0 ? 0 : (size_t)n < sizeof text - 1 ? (size_t)n : sizeof text - 2);
    out_frame(&e->out.frames, EL_ERROR, text, len);
}

static void sync_frame(engine_t *e, int reason)
{
    /* Without a record per step, the harness still learns each plant's state at the end. */
    if (!e->observe_plants)
        for (unsigned i = 0; i < e->nplants; i++)
            if (e->plants[i].window > 0)
                engine_record_plant(e, &e->plants[i]);
    out_flush(&e->out, &wire);
    uint8_t p[10];
    memcpy(p, &e->now, 8);
    p[8] = (uint8_t)reason;
    uint8_t met = 0;
    for (unsigned i = 0; i < e->nconds && i < 8; i++)
        if (e->conds[i].met)
            met |= (uint8_t)(1u << i);
    p[9] = met;
    out_frame(&wire, EL_SYNC, p, sizeof p);
}

/* ------------------------------------------------------------------ setup requests */

static engine_node_t *node_of(engine_t *e, rd_t *r)
{
    unsigned i = (unsigned)rd_le(r, 1);
    if (r->bad || i >= e->nnodes) {
        error(e, EERR_NAME, "no node %u (the bench has %u)", i, e->nnodes);
        return NULL;
    }
    return &e->nodes[i];
}

static void *pin_of(engine_t *e, engine_node_t *n, const char *name)
{
    void *pin = n->api->pin(name);
    if (pin == NULL)
        error(e, EERR_NAME, "%s: no pin %s", n->name, name);
    return pin;
}

static void req_node(engine_t *e, rd_t *r)
{
    uint32_t fcy = (uint32_t)rd_le(r, 4);
    char text[600], err[400];
    rd_rest(r, text, sizeof text);
    char *path = strchr(text, '\0') + 1;
    size_t name_len = strlen(text);
    if (name_len + 1 >= sizeof text || r->bad) {
        error(e, EERR_MALFORMED, "NODE: name\\0path expected");
        return;
    }
    int i = engine_add_node(e, text, path, fcy, err, sizeof err);
    if (i < 0) {
        error(e, EERR_LOAD, "node %s: %s", text, err);
        return;
    }
    engine_node_t *n = &e->nodes[i];
    char info[200];
    uint32_t f = n->fcy;
    info[0] = (char)i;
    memcpy(info + 1, &f, 4);
    int len = snprintf(info + 5, sizeof info - 5, "%s%c%s", n->api->device(), 0,
                       n->api->board());
    out_frame(&e->out.frames, EL_NODE_INFO, info, 5 + (size_t)(len > 0 ? len : 0));
}

static void req_preset(engine_t *e, rd_t *r)
{
    engine_node_t *n = node_of(e, r);
    int level = (int)rd_le(r, 1);
    char name[64];
    rd_rest(r, name, sizeof name);
    if (n == NULL)
        return;
    void *pin = pin_of(e, n, name);
    if (pin != NULL)
        n->api->pin_preset(pin, level);
}

static void req_bus(engine_t *e, rd_t *r)
{
    if (e->nbuses == ENGINE_MAX_BUSES) {
        error(e, EERR_FULL, "a bench has at most %d buses", ENGINE_MAX_BUSES);
        return;
    }
    bus_t *b = &e->buses[e->nbuses];
    memset(b, 0, sizeof *b);
    b->index = e->nbuses;
    b->baud = (uint32_t)rd_le(r, 4);
    b->master = (unsigned)rd_le(r, 1);
    unsigned master_unit = (unsigned)rd_le(r, 1);
    b->nslaves = (unsigned)rd_le(r, 1);
    if (r->bad || b->baud == 0 || b->nslaves > BUS_MAX_SLAVES ||
        (b->master != BUS_MASTER_HOST && b->master >= e->nnodes)) {
        error(e, EERR_MALFORMED, "BUS: bad master, baud or slave count");
        return;
    }
    if (b->master != BUS_MASTER_HOST) {
        b->master_uart = e->nodes[b->master].api->uart((int)master_unit);
        if (b->master_uart == NULL) {
            error(e, EERR_NAME, "%s has no UART%u", e->nodes[b->master].name, master_unit);
            return;
        }
    }
    for (unsigned s = 0; s < b->nslaves; s++) {
        engine_node_t *n = node_of(e, r);
        unsigned unit = (unsigned)rd_le(r, 1);
        char name[64];
        rd_name(r, name, sizeof name);
        if (n == NULL || r->bad)
            return;
        b->slave_node[s] = n->index;
        b->slave_uart[s] = n->api->uart((int)unit);
        if (b->slave_uart[s] == NULL) {
            error(e, EERR_NAME, "%s has no UART%u", n->name, unit);
            return;
        }
        if (name[0]) {
            b->slave_tx_pin[s] = pin_of(e, n, name);
            if (b->slave_tx_pin[s] == NULL)
                return;
            b->slave_tx_name[s] = strdup(name);
        }
    }
    e->nbuses++;
}

static void req_heartbeat(engine_t *e, rd_t *r)
{
    uint64_t period = rd_le(r, 8), width = rd_le(r, 8), jitter = rd_le(r, 8),
             seed = rd_le(r, 8);
    unsigned n = (unsigned)rd_le(r, 1);
    if (r->bad || period == 0 || width == 0 || width + jitter >= period || n > HB_MAX_SINKS) {
        error(e, EERR_MALFORMED, "HEARTBEAT: need 0 < width, width + jitter < period, <= %d "
                                 "nodes", HB_MAX_SINKS);
        return;
    }
    heartbeat_init(&e->hb, period, width, jitter, seed);
    for (unsigned i = 0; i < n; i++) {
        engine_node_t *nd = node_of(e, r);
        char name[64];
        rd_name(r, name, sizeof name);
        if (nd == NULL || r->bad)
            return;
        void *pin = pin_of(e, nd, name);
        if (pin == NULL)
            return;
        e->hb.sink_node[i] = nd->index;
        e->hb.sink_pin[i] = pin;
    }
    e->hb.nsinks = n;
    e->has_hb = 1;
}

static void req_plant(engine_t *e, rd_t *r)
{
    if (e->nplants == ENGINE_MAX_PLANTS) {
        error(e, EERR_FULL, "a bench has at most %d plants", ENGINE_MAX_PLANTS);
        return;
    }
    plant_t *pl = &e->plants[e->nplants];
    memset(pl, 0, sizeof *pl);
    engine_node_t *n = node_of(e, r);
    pl->pwm_channel = (int)rd_le(r, 1);
    pl->encoder_channel = (int)rd_le(r, 1);
    pl->adc_channel = (int)rd_le(r, 1);
    plant_params_t *p = &pl->p;
    p->encoder_cpr = (int32_t)rd_le(r, 4);
    p->decoding = (int32_t)rd_le(r, 4);
    double *d[] = {&p->supply_v, &p->resistance_ohm, &p->ke, &p->inertia, &p->friction,
                   &p->coulomb, &p->gear_ratio, &p->wheel_diameter_mm, &p->volts_per_amp,
                   &p->offset_v, &p->load_viscous, &p->generator_ke,
                   &p->generator_resistance_ohm, &p->load_resistance_ohm};
    for (size_t i = 0; i < sizeof d / sizeof d[0]; i++)
        *d[i] = rd_f64(r);
    p->has_load_resistance = !isnan(p->load_resistance_ohm);
    if (!p->has_load_resistance)
        p->load_resistance_ohm = 0.0;
    char name[64];
    rd_rest(r, name, sizeof name);
    if (n == NULL || r->bad || p->inertia <= 0 || p->resistance_ohm <= 0) {
        if (n != NULL)
            error(e, EERR_MALFORMED, "PLANT: bad parameters");
        return;
    }
    pl->node = n->index;
    if (name[0]) {
        pl->hbridge_pin = pin_of(e, n, name);
        if (pl->hbridge_pin == NULL)
            return;
    }
    pl->last_code = INT32_MIN;
    e->nplants++;
}

static void req_host(engine_t *e, rd_t *r)
{
    host_t *h = &e->host;
    memset(h, 0, sizeof *h);
    h->bus = (unsigned)rd_le(r, 1);
    h->reply_timeout_ms = (uint32_t)rd_le(r, 4);
    h->turnaround_ns = rd_le(r, 8);
    h->enable_guard_ns = rd_le(r, 8);
    h->poll_period_ms = (uint32_t)rd_le(r, 4);
    h->nlines = (unsigned)rd_le(r, 1);
    if (r->bad || h->bus >= e->nbuses || e->buses[h->bus].master != BUS_MASTER_HOST ||
        h->nlines != e->buses[h->bus].nslaves || h->poll_period_ms == 0) {
        error(e, EERR_MALFORMED, "HOST: the bus must exist, have the host as master and one "
                                 "line per slave");
        return;
    }
    h->baud = e->buses[h->bus].baud;
    for (unsigned i = 0; i < h->nlines; i++) {
        engine_node_t *n = &e->nodes[e->buses[h->bus].slave_node[i]];
        char cs[64], txen[64];
        rd_name(r, cs, sizeof cs);
        rd_name(r, txen, sizeof txen);
        if (r->bad)
            break;
        h->lines[i].id = '9';
        h->lines[i].cs_pin = cs[0] ? pin_of(e, n, cs) : NULL;
        h->lines[i].txen_pin = txen[0] ? pin_of(e, n, txen) : NULL;
    }
    proto_rx_setup(&h->rx, h->rx_data, sizeof h->rx_data);
    e->has_host = !r->bad;
}

/* ------------------------------------------------------------------ emulators */

static const char *const mcemu_inputs[MCEMU_INPUTS] = {"cs", "txen", "heartbeat"};

/* The input of emulator `i` named `pin` (MCEMU_IN_*), or -1 after an error. */
static int mcemu_input_of(engine_t *e, unsigned i, const char *pin)
{
    if (i >= e->nmcemu) {
        error(e, EERR_NAME, "no emulator %u (the bench has %u): send its MCEMU first", i,
              e->nmcemu);
        return -1;
    }
    for (int k = 0; k < MCEMU_INPUTS; k++)
        if (strcmp(pin, mcemu_inputs[k]) == 0)
            return k;
    error(e, EERR_NAME, "%s: no input %s (an emulator has cs, txen, heartbeat)",
          e->mcemu[i].name, pin);
    return -1;
}

static mcemu_t *mcemu_of(engine_t *e, rd_t *r, const char *what)
{
    unsigned i = (unsigned)rd_le(r, 1);
    if (r->bad || i >= e->nmcemu) {
        error(e, EERR_NAME, "%s: no emulator %u (the bench has %u)", what, i, e->nmcemu);
        return NULL;
    }
    return &e->mcemu[i];
}

static void req_mcemu(engine_t *e, rd_t *r)
{
    mcemu_params_t p;
    unsigned bus = (unsigned)rd_le(r, 1);
    mcemu_default_params(&p, 0);
    p.start_id = (uint8_t)rd_le(r, 1);
    p.wait_for_cs = (uint8_t)rd_le(r, 1);
    p.hb_lost_ms = (uint32_t)rd_le(r, 4);
    p.latency_ns = rd_le(r, 8);
    p.accel_mm_s2 = rd_f64(r);
    p.decel_mm_s2 = rd_f64(r);
    p.mm_per_count = rd_f64(r);
    p.wheel_diameter_mm = rd_f64(r);
    p.current_offset_ma = rd_f64(r);
    p.current_ma_per_mm_s = rd_f64(r);
    char name[MCEMU_NAME_MAX];
    rd_rest(r, name, sizeof name);
    if (r->bad) {
        error(e, EERR_MALFORMED, "MCEMU: bus u8, id u8, wait for cs u8, heartbeat lost ms u32, "
                                 "latency u64, 6 x f64, name");
        return;
    }
    /* Rates and geometry divide or scale the wheel: positive and finite, or nothing works. */
    const double positive[] = {p.accel_mm_s2, p.decel_mm_s2, p.mm_per_count,
                               p.wheel_diameter_mm};
    for (size_t i = 0; i < sizeof positive / sizeof positive[0]; i++)
        if (!(isfinite(positive[i]) && positive[i] > 0.0)) {
            error(e, EERR_MALFORMED, "MCEMU %s: acceleration, deceleration, mm per count and "
                                     "wheel diameter must be positive numbers", name);
            return;
        }
    if (!isfinite(p.current_offset_ma) || !isfinite(p.current_ma_per_mm_s) ||
        p.start_id == 0 || p.start_id == PROTO_BROADCAST_ID) {
        error(e, EERR_MALFORMED, "MCEMU %s: the current model must be finite and the start ID "
                                 "not the broadcast ID", name);
        return;
    }
    char err[200];
    if (engine_add_mcemu(e, name, bus, &p, err, sizeof err) < 0)
        error(e, EERR_STATE, "MCEMU %s: %s", name, err);
}

static void req_mcemu_ctl(engine_t *e, rd_t *r)
{
    mcemu_t *m = mcemu_of(e, r, "MCEMU_CTL");
    unsigned op = (unsigned)rd_le(r, 1);
    int64_t value = (int64_t)rd_le(r, 8);
    double real = rd_f64(r);
    if (m == NULL)
        return;
    if (r->bad || mcemu_ctl(m, e->now, op, value, real) != 0)
        error(e, EERR_MALFORMED, "MCEMU_CTL %s: op %u (1 delay ns >= 0, 2 drop n, 3 corrupt n, "
                                 "4 scale >= 0, 5 mute) with value %lld, real %g",
              m->name, op, (long long)value, real);
}

/* The answer's layout is part of the link (docs/engine.md, MCEMU_INFO): 96 bytes, packed. */
_Static_assert(sizeof(out_mcemu_t) == 96, "out_mcemu_t is 96 bytes on the link");

static void req_mcemu_query(engine_t *e, rd_t *r)
{
    out_mcemu_t q;
    memset(&q, 0, sizeof q);
    mcemu_t *m = mcemu_of(e, r, "MCEMU_QUERY");
    if (m != NULL) {
        q.t = m->horizon;
        q.emu = (uint8_t)m->index;
        q.id = m->id;
        q.enabled = m->enabled;
        q.hb_lost = m->hb_lost;
        q.mute = m->mute;
        q.driven = m->driven;
        q.status = m->status;
        q.target_mm_s = m->target_mm_s;
        q.speed_mm_s = m->speed_mm_s;
        q.travel_mm = m->travel_mm;
        q.scale = m->speed_scale;
        q.counts_total = m->counts_total;
        q.counts = m->counts;
        q.kvel = m->kvel;
        q.kp = m->kp;
        q.ki = m->ki;
        q.kd = m->kd;
        q.hb_missed = m->hb_missed;
        q.requests = m->requests;
        q.replies = m->replies;
        q.dropped = m->replies_dropped;
        q.corrupted = m->replies_corrupted;
        q.delay_ns = m->delay_ns;
    }
    out_frame(&e->out.frames, EL_MCEMU_INFO, &q, sizeof q); /* the answer, after any error */
}

static void req_net(engine_t *e, rd_t *r)
{
    if (e->nnets == ENGINE_MAX_NETS) {
        error(e, EERR_FULL, "a bench has at most %d nets", ENGINE_MAX_NETS);
        return;
    }
    net_t *net = &e->nets[e->nnets];
    engine_node_t *src = node_of(e, r);
    char name[64];
    rd_name(r, name, sizeof name);
    unsigned n = (unsigned)rd_le(r, 1);
    if (src == NULL || r->bad || n > 4) {
        error(e, EERR_MALFORMED, "NET: node, output name and up to 4 sinks");
        return;
    }
    net->src_node = src->index;
    net->src_name = strdup(name);
    for (unsigned i = 0; i < n; i++) {
        unsigned ref = (unsigned)rd_le(r, 1);
        char pin[64];
        rd_name(r, pin, sizeof pin);
        if (r->bad) {
            error(e, EERR_MALFORMED, "NET: node u8, len u8 pin per sink");
            return;
        }
        if (ref & ENGINE_EMU_REF) {
            int input = mcemu_input_of(e, ref & ~ENGINE_EMU_REF, pin);
            if (input < 0)
                return;
            net->sink_emu[i] = 1;
            net->sink_input[i] = (uint8_t)input;
            net->sink_node[i] = ref & ~ENGINE_EMU_REF;
            net->sink_pin[i] = NULL;
            continue;
        }
        if (ref >= e->nnodes) {
            error(e, EERR_NAME, "no node %u (the bench has %u)", ref, e->nnodes);
            return;
        }
        engine_node_t *s = &e->nodes[ref];
        net->sink_emu[i] = 0;
        net->sink_node[i] = s->index;
        net->sink_pin[i] = pin_of(e, s, pin);
        if (net->sink_pin[i] == NULL)
            return;
    }
    net->nsinks = n;
    e->nnets++;
}

/* The plant of a node, by index into the engine's plants; -1 if it has none. */
static int plant_index_of(const engine_t *e, unsigned node)
{
    for (unsigned i = 0; i < e->nplants; i++)
        if (e->plants[i].node == node)
            return (int)i;
    return -1;
}

/* A wheel of the robot: the node must exist and have a plant (its plant index), or be an
 * emulator (ENGINE_EMU_REF | its index: that index, *emu set); -1 after an error. */
static int robot_wheel(engine_t *e, unsigned node, const char *which, int *emu)
{
    *emu = (node & ENGINE_EMU_REF) != 0;
    if (*emu) {
        unsigned i = node & ~ENGINE_EMU_REF;
        if (i < e->nmcemu)
            return (int)i;
        error(e, EERR_NAME, "ROBOT: no emulator %u for the %s wheel (the bench has %u)", i,
              which, e->nmcemu);
        return -1;
    }
    if (node >= e->nnodes) {
        error(e, EERR_NAME, "ROBOT: no node %u for the %s wheel (the bench has %u)", node, which,
              e->nnodes);
        return -1;
    }
    int i = plant_index_of(e, node);
    if (i < 0)
        error(e, EERR_NAME, "ROBOT: %s (the %s wheel) has no plant: send its PLANT first",
              e->nodes[node].name, which);
    return i;
}

/* 1 if v is a finite number above (strict) or at least `low`; else an error naming it. */
static int robot_value(engine_t *e, const char *what, double v, double low, int strict)
{
    if (isfinite(v) && (strict ? v > low : v >= low))
        return 1;
    error(e, EERR_MALFORMED, "ROBOT: %s = %g: must be a finite number %s %g", what, v,
          strict ? ">" : ">=", low);
    return 0;
}

static void req_robot(engine_t *e, rd_t *r)
{
    if (e->has_robot) {
        error(e, EERR_STATE, "ROBOT: the bench has a robot already");
        return;
    }
    unsigned left = (unsigned)rd_le(r, 1), right = (unsigned)rd_le(r, 1);
    double d_left = rd_f64(r), d_right = rd_f64(r), wheelbase = rd_f64(r);
    double slip = rd_f64(r), floor_sigma = rd_f64(r);
    uint64_t seed = rd_le(r, 8);
    uint32_t record_ms = (uint32_t)rd_le(r, 4);
    /* One read per statement: the expressions of an initializer list are not sequenced. */
    kin_pose_t start;
    start.x = rd_f64(r);
    start.y = rd_f64(r);
    start.theta = rd_f64(r);
    unsigned sensor_node = (unsigned)rd_le(r, 1);
    kin_sensor_t sensor;
    sensor.range_mm = rd_f64(r);
    sensor.offset_mm = rd_f64(r);
    sensor.half_angle_rad = rd_f64(r);
    char pin[64];
    rd_name(r, pin, sizeof pin);
    if (r->bad || r->n != 0) {
        error(e, EERR_MALFORMED, "ROBOT: expected left u8, right u8, 5 x f64, seed u64, "
                                 "record ms u32, 3 x f64, sensor node u8, 3 x f64, len u8 pin");
        return;
    }
    int lemu, remu;
    int li = robot_wheel(e, left, "left", &lemu), ri = robot_wheel(e, right, "right", &remu);
    if (li < 0 || ri < 0)
        return;
    if (li == ri && lemu == remu) {
        error(e, EERR_MALFORMED, "ROBOT: the left and the right wheel are the same %s (%s)",
              lemu ? "emulator" : "plant", lemu ? e->mcemu[li].name : e->nodes[left].name);
        return;
    }
    if (!robot_value(e, "wheel diameter left (mm)", d_left, 0.0, 1) ||
        !robot_value(e, "wheel diameter right (mm)", d_right, 0.0, 1) ||
        !robot_value(e, "wheelbase (mm)", wheelbase, 0.0, 1) ||
        !robot_value(e, "slip sigma", slip, 0.0, 0) ||
        !robot_value(e, "floor sigma (mm per sqrt mm)", floor_sigma, 0.0, 0) ||
        !robot_value(e, "start x (mm)", start.x, -INFINITY, 1) ||
        !robot_value(e, "start y (mm)", start.y, -INFINITY, 1) ||
        !robot_value(e, "start theta (rad)", start.theta, -INFINITY, 1))
        return;
    void *sensor_pin = NULL;
    if (sensor_node != 0xFF) {
        if (sensor_node >= e->nnodes) {
            error(e, EERR_NAME, "ROBOT: no node %u for the obstacle sensor (the bench has %u)",
                  sensor_node, e->nnodes);
            return;
        }
        if (!robot_value(e, "sensor range (mm)", sensor.range_mm, 0.0, 0) ||
            !robot_value(e, "sensor offset (mm)", sensor.offset_mm, -INFINITY, 1) ||
            !robot_value(e, "sensor half angle (rad)", sensor.half_angle_rad, 0.0, 1))
            return;
        if (sensor.half_angle_rad > M_PI) {
            error(e, EERR_MALFORMED, "ROBOT: sensor half angle %g rad: at most pi",
                  sensor.half_angle_rad);
            return;
        }
        if (pin[0] == '\0') {
            error(e, EERR_MALFORMED, "ROBOT: the obstacle sensor needs a pin name");
            return;
        }
        sensor_pin = pin_of(e, &e->nodes[sensor_node], pin);
        if (sensor_pin == NULL)
            return;
    }
    robot_t *rb = &e->robot;
    memset(rb, 0, sizeof *rb);
    rb->left.kind = lemu ? KIN_WHEEL_MCEMU : KIN_WHEEL_PLANT;
    rb->left.index = (unsigned)li;
    rb->right.kind = remu ? KIN_WHEEL_MCEMU : KIN_WHEEL_PLANT;
    rb->right.index = (unsigned)ri;
    rb->d_left_mm = d_left;
    rb->d_right_mm = d_right;
    rb->wheelbase_mm = wheelbase;
    rb->slip_sigma = slip;
    rb->floor_sigma_mm = floor_sigma;
    rb->seed = seed;
    rb->record_ms = record_ms;
    rb->has_sensor = sensor_pin != NULL;
    rb->sensor_node = sensor_node;
    rb->sensor_pin = sensor_pin;
    rb->sensor = sensor;
    robot_init(rb, &start);
    /* The wheels' rotation is counted from where the plants are now (0 before START). */
    if (!lemu)
        rb->counts_left = e->plants[li].s.position_counts;
    if (!remu)
        rb->counts_right = e->plants[ri].s.position_counts;
    e->has_robot = 1;
}

/* ------------------------------------------------------------------ run-time requests */

static void req_obstacle(engine_t *e, rd_t *r)
{
    unsigned op = (unsigned)rd_le(r, 1);
    kin_obstacle_t o;
    o.x = rd_f64(r);
    o.y = rd_f64(r);
    o.r = rd_f64(r);
    if (r->bad || op > 1) {
        error(e, EERR_MALFORMED, "OBSTACLE: op u8 (0 add, 1 clear all), x f64, y f64, r f64");
        return;
    }
    if (!e->has_robot) {
        error(e, EERR_STATE, "OBSTACLE: the bench has no robot");
        return;
    }
    if (op == 1) {
        e->robot.nobstacles = 0;
        return;
    }
    if (!isfinite(o.x) || !isfinite(o.y) || !isfinite(o.r) || o.r <= 0.0) {
        error(e, EERR_MALFORMED, "OBSTACLE: x = %g, y = %g, r = %g: finite, with r > 0 (mm)",
              o.x, o.y, o.r);
        return;
    }
    if (robot_add_obstacle(&e->robot, &o) != 0)
        error(e, EERR_FULL, "OBSTACLE: at most %d obstacles", ROBOT_MAX_OBSTACLES);
}

static void req_pose(engine_t *e)
{
    out_pose_t rec;
    memset(&rec, 0, sizeof rec);
    if (e->has_robot)
        robot_to_record(&e->robot, &rec);
    else
        error(e, EERR_STATE, "POSE: the bench has no robot");
    out_frame(&e->out.frames, EL_POSE_INFO, &rec, sizeof rec); /* the answer, after any error */
}


static void req_run(engine_t *e, rd_t *r)
{
    uint64_t until = rd_le(r, 8), check = rd_le(r, 8);
    unsigned n = (unsigned)rd_le(r, 1);
    if (r->bad || n > ENGINE_MAX_CONDS) {
        error(e, EERR_MALFORMED, "RUN: until, check, at most %d conditions", ENGINE_MAX_CONDS);
        sync_frame(e, SYNC_TIME);
        return;
    }
    if (until < e->now) {
        error(e, EERR_PAST, "RUN until %llu ns: before the current virtual time %llu ns",
              (unsigned long long)until, (unsigned long long)e->now);
        sync_frame(e, SYNC_TIME);
        return;
    }
    e->nconds = 0;
    for (unsigned i = 0; i < n; i++) {
        cond_t *c = &e->conds[i];
        memset(c, 0, sizeof *c);
        c->kind = (uint8_t)rd_le(r, 1);
        c->node = (uint8_t)rd_le(r, 1);
        c->state = (uint8_t)rd_le(r, 1);
        c->op = (uint8_t)rd_le(r, 1);
        c->seq = (uint32_t)rd_le(r, 4);
        c->value = (int64_t)rd_le(r, 8);
        rd_name(r, c->name, sizeof c->name);
    }
    if (r->bad) {
        error(e, EERR_MALFORMED, "RUN: malformed condition");
        sync_frame(e, SYNC_TIME);
        return;
    }
    e->nconds = n;
    e->has_var_conds = 0;
    for (unsigned i = 0; i < n; i++)
        e->has_var_conds |= e->conds[i].kind == COND_VAR;
    int reason = engine_run(e, until, check);
    sync_frame(e, reason);
    e->nconds = 0;
}

static void req_submit(engine_t *e, rd_t *r)
{
    host_txn_t t;
    memset(&t, 0, sizeof t);
    t.seq = (uint32_t)rd_le(r, 4);
    t.mc = (uint8_t)rd_le(r, 1);
    t.reply = (uint8_t)rd_le(r, 1);
    int front = (int)rd_le(r, 1);
    t.id = (uint8_t)rd_le(r, 1);
    t.cmd = (uint8_t)rd_le(r, 1);
    t.timeout_ms = (uint32_t)rd_le(r, 4);
    if (r->bad || !e->has_host || r->n > HOST_TX_MAX) {
        error(e, EERR_MALFORMED, "SUBMIT: needs a host and at most %d bytes", HOST_TX_MAX);
        return;
    }
    t.n = (uint16_t)r->n;
    memcpy(t.bytes, r->p, r->n);
    if (host_submit(&e->host, &t, front) != 0)
        error(e, EERR_FULL, "SUBMIT: the host's queue is full");
}

static void req_host_pin(engine_t *e, rd_t *r)
{
    uint64_t t = rd_le(r, 8);
    unsigned line = (unsigned)rd_le(r, 1), which = (unsigned)rd_le(r, 1),
             level = (unsigned)rd_le(r, 1);
    if (r->bad || !e->has_host || line >= e->host.nlines || which > 1) {
        error(e, EERR_MALFORMED, "HOST_PIN: line, which (0 cs, 1 txen), level");
        return;
    }
    if (t < e->now) {
        error(e, EERR_PAST, "HOST_PIN at %llu ns: in the past", (unsigned long long)t);
        return;
    }
    host_set_pin(e, &e->host, line, (int)which, t, (int)level);
}

static void req_line_fault(engine_t *e, rd_t *r)
{
    unsigned line = (unsigned)rd_le(r, 1);
    uint32_t ppm = (uint32_t)rd_le(r, 4);
    uint64_t seed = rd_le(r, 8);
    if (r->bad || !e->has_host || line >= e->host.nlines || ppm > 1000000u) {
        error(e, EERR_MALFORMED, "LINE_FAULT: line, drop ppm 0..1000000, seed");
        return;
    }
    host_line_fault(&e->host, line, ppm, seed);
}

static void req_poll(engine_t *e, rd_t *r)
{
    host_t *h = &e->host;
    int on = (int)rd_le(r, 1);
    uint32_t period = (uint32_t)rd_le(r, 4);
    unsigned n = (unsigned)rd_le(r, 1);
    if (r->bad || !e->has_host || n != h->nlines || period == 0) {
        error(e, EERR_MALFORMED, "POLL: on, period ms, one ID per line");
        return;
    }
    for (unsigned i = 0; i < n; i++) {
        uint8_t id = (uint8_t)rd_le(r, 1);
        h->lines[i].assigned = id != 0;
        if (id != 0)
            h->lines[i].id = id;
    }
    uint64_t p = (uint64_t)period * NS_PER_MS;
    if (on && (!h->polling || h->poll_period_ms != period))
        h->next_poll = (e->now + p - 1) / p * p; /* keep the grid of the period */
    h->poll_period_ms = period;
    h->polling = on;
}

static void req_hb(engine_t *e, rd_t *r)
{
    unsigned op = (unsigned)rd_le(r, 1);
    int64_t first = (int64_t)rd_le(r, 8), count = (int64_t)rd_le(r, 8);
    if (r->bad || !e->has_hb) {
        error(e, EERR_MALFORMED, "HB: the bench has no heartbeat");
        return;
    }
    /* "Now" is the first period whose pulse is not queued yet. */
    int64_t next = e->hb.next_period;
    if (op == 0) {
        if (first < next)
            error(e, EERR_PAST, "HB: period %lld is already queued (next: %lld)",
                  (long long)first, (long long)next);
        else if (heartbeat_gap(&e->hb, first, count) != 0)
            error(e, EERR_FULL, "HB: too many gaps");
    } else if (op == 1) {
        if (heartbeat_gap(&e->hb, next, -1) != 0)
            error(e, EERR_FULL, "HB: too many gaps");
    } else {
        heartbeat_resume(&e->hb, next);
    }
}

static plant_t *plant_of(engine_t *e, unsigned node)
{
    for (unsigned i = 0; i < e->nplants; i++)
        if (e->plants[i].node == node)
            return &e->plants[i];
    error(e, EERR_NAME, "node %u has no plant", node);
    return NULL;
}

static void req_plant_fault(engine_t *e, rd_t *r)
{
    unsigned node = (unsigned)rd_le(r, 1);
    plant_fault_t f = {.kind = (uint8_t)rd_le(r, 1)};
    f.window = (int64_t)rd_le(r, 8);
    f.windows = (int64_t)rd_le(r, 8);
    f.value = rd_f64(r);
    if (r->bad || f.kind < PLANT_FAULT_LOAD || f.kind > PLANT_FAULT_MOTOR_REVERSED) {
        error(e, EERR_MALFORMED, "PLANT_FAULT: node, kind 1..5, window, windows, value");
        return;
    }
    plant_t *pl = plant_of(e, node);
    if (pl == NULL)
        return;
    if (f.window < pl->window)
        error(e, EERR_PAST, "PLANT_FAULT: window %lld is past (next: %lld)",
              (long long)f.window, (long long)pl->window);
    else if (plant_add_fault(pl, &f) != 0)
        error(e, EERR_FULL, "PLANT_FAULT: too many faults queued");
}

static void req_plant_query(engine_t *e, rd_t *r)
{
    unsigned node = (unsigned)rd_le(r, 1);
    int64_t window = (int64_t)rd_le(r, 8);
    plant_t *pl = r->bad ? NULL : plant_of(e, node);
    int64_t v = 0;
    if (pl != NULL && plant_counts_out_after(pl, window, &v) != 0)
        error(e, EERR_PAST, "PLANT_QUERY: window %lld is not in the history", (long long)window);
    uint8_t p[17]; /* the answer, after any error */
    p[0] = (uint8_t)node;
    memcpy(p + 1, &window, 8);
    memcpy(p + 9, &v, 8);
    out_frame(&e->out.frames, EL_PLANT_INFO, p, sizeof p);
}

static void req_stats(engine_t *e)
{
    size_t at = out_begin(&e->out.frames, EL_STATS);
    for (unsigned i = 0; i < e->nnodes; i++) {
        uint64_t v[4];
        e->nodes[i].api->stats(&v[0], &v[1], &v[2], &v[3]);
        out_put(&e->out.frames, v, sizeof v);
    }
    out_end(&e->out.frames, at);
}

static void start(engine_t *e)
{
    if (e->nnodes == 0) {
        error(e, EERR_STATE, "START: the bench has no node");
        sync_frame(e, SYNC_TIME);
        return;
    }
    uint64_t qmax = engine_max_quantum(e);
    if (e->quantum == 0)
        e->quantum = qmax;
    if (e->quantum > qmax || NS_PER_MS % e->quantum != 0) {
        error(e, EERR_MALFORMED, "QUANTUM %llu ns: must divide 1 ms and be at most %llu ns "
                                 "(the shortest UART frame, the host's turnaround)",
              (unsigned long long)e->quantum, (unsigned long long)qmax);
        e->quantum = 0;
        sync_frame(e, SYNC_TIME); /* the answer, after the error: the bench is not started */
        return;
    }
    engine_start(e);
    sync_frame(e, e->died ? SYNC_DIED : SYNC_TIME);
}

/* One request. Returns 0 to go on, 1 to quit. */
static int handle(engine_t *e, uint8_t type, const uint8_t *p, size_t n)
{
    rd_t r = {p, n, 0};
    int setup = type >= EQ_NODE && type <= EQ_START;
    if (setup && e->started) {
        error(e, EERR_STATE, "request 0x%02x: the bench is already started", type);
        return 0;
    }
    /* Obstacles belong to the world, and the pose is defined from the start: both may come
     * before START. */
    int any_time = type == EQ_QUIT || type == EQ_STATS || type == EQ_OBSTACLE ||
                   type == EQ_POSE || type == EQ_MCEMU_CTL || type == EQ_MCEMU_QUERY;
    if (!setup && !any_time && !e->started) {
        error(e, EERR_STATE, "request 0x%02x: START the bench first", type);
        /* Requests with an answer still get it (after the error). */
        if (type == EQ_RUN)
            sync_frame(e, SYNC_TIME);
        else if (type == EQ_NODE_REQ && n >= 2 && (p[1] == 0x09 || p[1] == 0x0A))
            out_frame(&e->out.frames, EL_NODE_OUT, p, 1);
        else if (type == EQ_PLANT_QUERY) {
            uint8_t none[17] = {0};
            out_frame(&e->out.frames, EL_PLANT_INFO, none, sizeof none);
        }
        return 0;
    }
    switch (type) {
    case EQ_NODE:
        req_node(e, &r);
        break;
    case EQ_PRESET:
        req_preset(e, &r);
        break;
    case EQ_BUS:
        req_bus(e, &r);
        break;
    case EQ_HEARTBEAT:
        req_heartbeat(e, &r);
        break;
    case EQ_PLANT:
        req_plant(e, &r);
        break;
    case EQ_QUANTUM:
        e->quantum = rd_le(&r, 8);
        break;
    case EQ_HOST:
        req_host(e, &r);
        break;
    case EQ_NET:
        req_net(e, &r);
        break;
    case EQ_OBSERVE:
        e->observe_plants = (int)rd_le(&r, 1);
        break;
    case EQ_ROBOT:
        req_robot(e, &r);
        break;
    case EQ_MCEMU:
        req_mcemu(e, &r);
        break;
    case EQ_START:
        start(e);
        break;
    case EQ_NODE_REQ: {
        engine_node_t *nd = node_of(e, &r);
        uint8_t t = (uint8_t)rd_le(&r, 1);
        /* A read is always answered with a NODE_OUT (empty after an error). */
        int read = t == 0x09 || t == 0x0A;
        size_t alen = 0;
        const uint8_t *ans = NULL;
        if (nd != NULL && !r.bad && nd->dead) {
            error(e, EERR_STATE, "%s is dead", nd->name);
        } else if (nd != NULL && !r.bad) {
            nd->api->request(t, r.p, r.n);
            ans = nd->api->answers(&alen);
        }
        if (alen || read) {
            size_t at = out_begin(&e->out.frames, EL_NODE_OUT);
            uint8_t idx = nd != NULL ? (uint8_t)nd->index : 0xFF;
            out_put(&e->out.frames, &idx, 1);
            out_put(&e->out.frames, ans, alen);
            out_end(&e->out.frames, at);
            if (alen)
                nd->api->answers_clear();
        }
        break;
    }
    case EQ_RUN:
        req_run(e, &r);
        break;
    case EQ_SUBMIT:
        req_submit(e, &r);
        break;
    case EQ_HOST_PIN:
        req_host_pin(e, &r);
        break;
    case EQ_POLL:
        req_poll(e, &r);
        break;
    case EQ_LINE_FAULT:
        req_line_fault(e, &r);
        break;
    case EQ_HB:
        req_hb(e, &r);
        break;
    case EQ_PLANT_FAULT:
        req_plant_fault(e, &r);
        break;
    case EQ_PLANT_QUERY:
        req_plant_query(e, &r);
        break;
    case EQ_STATS:
        req_stats(e);
        break;
    case EQ_OBSTACLE:
        req_obstacle(e, &r);
        break;
    case EQ_POSE:
        req_pose(e);
        break;
    case EQ_MCEMU_CTL:
        req_mcemu_ctl(e, &r);
        break;
    case EQ_MCEMU_QUERY:
        req_mcemu_query(e, &r);
        break;
    case EQ_QUIT:
        return 1;
    default:
        error(e, EERR_MALFORMED, "unknown request 0x%02x", type);
        break;
    }
    return 0;
}

/* ------------------------------------------------------------------ serving */

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static uint8_t *ibuf;
static size_t ilen, icap;
/* Poll stdin this long before sleeping in the kernel (a lock-step harness answers within
 * microseconds; a pipe wake-up costs tens of them). */
static uint64_t spin_ns = 50000;

static ssize_t read_more(void)
{
    if (icap - ilen < 65536) {
        size_t cap = icap ? icap * 2 : 1 << 17;
        uint8_t *p = realloc(ibuf, cap);
        if (p == NULL)
            return -1;
        ibuf = p;
        icap = cap;
    }
    uint64_t until = spin_ns ? mono_ns() + spin_ns : 0;
    for (;;) {
        ssize_t r = read(STDIN_FILENO, ibuf + ilen, icap - ilen);
        if (r >= 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR))
            return r;
        if (errno == EINTR)
            continue;
        if (until == 0 || mono_ns() > until) {
            struct pollfd pfd = {.fd = STDIN_FILENO, .events = POLLIN};
            if (poll(&pfd, 1, -1) < 0 && errno != EINTR)
                return -1;
            until = spin_ns ? mono_ns() + spin_ns : 0;
        }
    }
}

int elink_serve(engine_t *e)
{
    signal(SIGPIPE, SIG_IGN);
    fcntl(STDIN_FILENO, F_SETFL, fcntl(STDIN_FILENO, F_GETFL) | O_NONBLOCK);
    const char *spin = getenv("ENGINE_SPIN_US");
    if (spin != NULL)
        spin_ns = strtoull(spin, NULL, 10) * 1000u;
    uint8_t hello[2] = {ENGINE_LINK_VERSION, 0};
    out_frame(&wire, EL_HELLO, hello, 2);
    flush_wire();
    size_t pos = 0;
    for (;;) {
        while (ilen - pos >= 5) {
            size_t len = (size_t)ibuf[pos + 1] | (size_t)ibuf[pos + 2] << 8 |
                         (size_t)ibuf[pos + 3] << 16 | (size_t)ibuf[pos + 4] << 24;
            if (ilen - pos < 5 + len)
                break;
            uint8_t type = ibuf[pos];
            const uint8_t *p = ibuf + pos + 5;
            pos += 5 + len;
            if (type == EQ_REALTIME && e->started && len == 1) {
                sync_frame(e, SYNC_TIME);
                flush_wire();
                return engine_realtime(e, p[0] != 0, stdout);
            }
            int quit = handle(e, type, p, len);
            if (e->out.frames.len)
                out_flush(&e->out, &wire);
            if (quit) {
                out_frame(&wire, EL_BYE, NULL, 0);
                flush_wire();
                return 0;
            }
        }
        flush_wire();
        if (pos > 0) {
            memmove(ibuf, ibuf + pos, ilen - pos);
            ilen -= pos;
            pos = 0;
        }
        ssize_t r = read_more();
        if (r <= 0)
            return 0; /* end of input: the harness has let go */
        ilen += (size_t)r;
    }
}
