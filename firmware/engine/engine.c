/*
 * The quantum loop (docs/engine.md, "Synchronisation"). Virtual time advances in quanta of Q
 * ns on the grid k Q, Q a divisor of 1 ms and at most the shortest UART frame of the bench.
 * In the quantum [B, E]:
 *
 *   1. the components that drive nodes put their inputs for [B, E) into the nodes' queues at
 *      their exact times: the plants (at each 1 ms boundary, from the PWM duty and H-bridge
 *      state at that instant), the robot they drive (its obstacle sensor's level at the
 *      window start), the heartbeat, the supervisor emulator's own initiatives;
 *   2. every node runs, in bench order, through every event at or before E; its outputs are
 *      routed at once: a pin edge to a node later in the order arrives at its exact time
 *      (that node has not run the quantum yet), to an earlier node at E (the only inexact
 *      crossing, error < Q; the dsNavCon wiring has none); a UART byte crosses by its start
 *      and arrives at its exact end, which is at least one frame >= Q ahead, so after E;
 *   3. the return wires are settled: every byte complete by E is final (every sender has run
 *      past it), collisions are merged, and the bytes go to the supervisor emulator, whose
 *      reactions take effect a turnaround >= Q later, so in the future of every node.
 *
 * Nothing here depends on the wall clock or on the host's scheduling: the same inputs give
 * the same bytes at the same ns.
 */
#include "engine.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "link.h"
#include "vmcu.h"

#define EVENT_CHUNK 256
#define ADC_STEP_V (4.096 / 1024) /* VREF+ 4.096 V, 10 bits: volts are sent only when the
                                      conversion result would change */

static const uint64_t quanta_ns[] = {1000000, 500000, 250000, 200000, 125000, 100000, 50000,
                                     40000, 25000, 20000, 10000, 8000, 5000, 4000, 2000, 1000};

int engine_add_node(engine_t *e, const char *name, const char *path, uint32_t fcy, char *err,
                    size_t errcap)
{
    if (e->nnodes == ENGINE_MAX_NODES) {
        snprintf(err, errcap, "a bench has at most %d nodes", ENGINE_MAX_NODES);
        return -1;
    }
    engine_node_t *n = &e->nodes[e->nnodes];
    memset(n, 0, sizeof *n);
    n->eng = e;
    n->index = e->nnodes;
    n->fd = -1;
    snprintf(n->name, sizeof n->name, "%s", name);
    if (node_load(n, path, err, errcap) != 0)
        return -1;
    if (node_init(n, fcy) != 0) {
        snprintf(err, errcap, "%s: the node did not initialise", path);
        node_unload(n);
        return -1;
    }
    return (int)e->nnodes++;
}

uint64_t engine_max_quantum(const engine_t *e)
{
    uint64_t limit = NS_PER_MS;
    for (unsigned i = 0; i < e->nbuses; i++) {
        uint64_t frame = 10u * 1000000000ull / e->buses[i].baud;
        if (frame < limit)
            limit = frame;
    }
    if (e->has_host && e->host.turnaround_ns < limit)
        limit = e->host.turnaround_ns;
    for (size_t i = 0; i < sizeof quanta_ns / sizeof quanta_ns[0]; i++)
        if (quanta_ns[i] <= limit)
            return quanta_ns[i];
    return 1000;
}

/* ------------------------------------------------------------------ records */

void engine_note(engine_t *e, uint64_t t, unsigned node, const char *fmt, ...)
{
    char text[256];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    if (n < 0)
        return;
    size_t len = (size_t)n < sizeof text ? (size_t)n : sizeof text - 1;
    size_t at = out_begin(&e->out.frames, EL_NOTE);
    uint8_t nd = (uint8_t)node;
    out_put(&e->out.frames, &t, 8);
    out_put(&e->out.frames, &nd, 1);
    out_put(&e->out.frames, text, len);
    out_end(&e->out.frames, at);
}

void engine_record_byte(engine_t *e, const bus_t *b, const bus_byte_t *byte, unsigned node)
{
    out_uart_t r = {.start = byte->start, .done = byte->done, .bus = (uint8_t)b->index,
                    .sender = byte->sender, .byte = byte->byte, .flags = byte->flags,
                    .node = (uint8_t)node};
    out_put(&e->out.uart, &r, sizeof r);
}

void engine_record_host_pin(engine_t *e, uint64_t t, unsigned line, int which, int level)
{
    out_host_pin_t r = {.t = t, .slave = (uint8_t)line, .which = (uint8_t)which,
                        .level = (uint8_t)level};
    out_put(&e->out.host_pins, &r, sizeof r);
}

typedef struct __attribute__((packed)) {
    uint32_t seq;
    uint8_t status, mc, poll, req_id, req_cmd, reply_id, reply_cmd, reply_len;
    uint64_t sent, end, done;
} out_txn_t;

void engine_txn_done(engine_t *e, const host_txn_t *t, int status, uint64_t done,
                     const proto_rx_t *reply)
{
    out_txn_t r = {.seq = t->seq, .status = (uint8_t)status, .mc = t->mc, .poll = t->poll,
                   .req_id = t->id, .req_cmd = t->cmd, .sent = t->sent, .end = t->end,
                   .done = done};
    if (reply != NULL) {
        r.reply_id = reply->id;
        r.reply_cmd = reply->cmd;
        r.reply_len = reply->n;
    }
    size_t at = out_begin(&e->out.frames, EL_TXN);
    out_put(&e->out.frames, &r, sizeof r);
    if (reply != NULL)
        out_put(&e->out.frames, reply->data, reply->n);
    out_end(&e->out.frames, at);
    for (unsigned i = 0; i < e->nconds; i++)
        if (e->conds[i].kind == COND_TXN && e->conds[i].seq == t->seq)
            e->conds[i].met = 1;
}

void engine_packet_seen(engine_t *e, unsigned bus, uint8_t id, uint8_t cmd)
{
    for (unsigned i = 0; i < e->nconds; i++) {
        cond_t *c = &e->conds[i];
        uint8_t want_id = (uint8_t)(c->seq >> 8), want_cmd = (uint8_t)c->seq;
        if (c->kind == COND_PACKET && c->node == bus && (want_id == 0 || want_id == id) &&
            (want_cmd == 0 || want_cmd == cmd))
            c->met = 1;
    }
}

/* A debug variable of a node, through the node's own READ_VAR (-1: no such variable). */
static int read_var(engine_node_t *n, const char *name, int64_t *value)
{
    size_t len;
    n->api->answers(&len);
    size_t before = len;
    n->api->request(0x09, (const uint8_t *)name, strlen(name));
    const uint8_t *a = n->api->answers(&len);
    int ok = -1;
    if (len >= before + 3 + 9 && a[before] == 0x88) {
        uint64_t v = 0;
        for (unsigned i = 0; i < 8; i++)
            v |= (uint64_t)a[before + 3 + i] << (8 * i);
        *value = (int64_t)v;
        ok = 0;
        if (before == 0)
            n->api->answers_clear(); /* the engine's own read is no answer for the harness */
    }
    return ok;
}

/* Evaluate the variable conditions (at a check boundary). */
static void check_vars(engine_t *e)
{
    for (unsigned i = 0; i < e->nconds; i++) {
        cond_t *c = &e->conds[i];
        if (c->kind != COND_VAR || c->met || c->node >= e->nnodes || e->nodes[c->node].dead)
            continue;
        int64_t v;
        if (read_var(&e->nodes[c->node], c->name, &v) != 0) {
            c->kind = 0; /* no such variable: its ERROR goes to the harness, once */
            continue;
        }
        switch (c->op) {
        case OP_EQ: c->met = v == c->value; break;
        case OP_NE: c->met = v != c->value; break;
        case OP_LT: c->met = v < c->value; break;
        case OP_LE: c->met = v <= c->value; break;
        case OP_GT: c->met = v > c->value; break;
        default: c->met = v >= c->value; break;
        }
    }
}

/* A node's trap or hang, as a control-link v1 frame (what hil/sim/link.py decodes). */
static void record_fatal(engine_t *e, const engine_node_t *n, const vmcu_node_event_t *ev)
{
    size_t name_len = ev->name ? strlen(ev->name) : 0;
    size_t at = out_begin(&e->out.frames, EL_NODE_OUT);
    uint8_t head[4] = {(uint8_t)n->index, ev->type == VMCU_EV_TRAP ? 0x86 : 0x87, 0, 0};
    size_t plen = (ev->type == VMCU_EV_TRAP ? 9 : 12) + name_len;
    head[2] = (uint8_t)plen;
    head[3] = (uint8_t)(plen >> 8);
    out_put(&e->out.frames, head, 4);
    out_put(&e->out.frames, &ev->t_ns, 8);
    if (ev->type == VMCU_EV_TRAP)
        out_put(&e->out.frames, &ev->a, 1);
    else
        out_put(&e->out.frames, &ev->count, 4);
    out_put(&e->out.frames, ev->name, name_len);
    out_end(&e->out.frames, at);
}

/* An I2C transfer's byte or STOP (the harness is the bus master), as the control-link v1
 * I2C_EVENT frame the node itself would encode (docs/vmcu.md). */
static void record_i2c(engine_t *e, const engine_node_t *n, const vmcu_node_event_t *ev)
{
    uint8_t p[4 + 15];
    p[0] = (uint8_t)n->index;
    p[1] = LINK_I2C_EVENT;
    p[2] = 15;
    p[3] = 0;
    for (unsigned i = 0; i < 8; i++)
        p[4 + i] = (uint8_t)(ev->t_ns >> (8 * i));
    p[12] = ev->a;
    p[13] = (uint8_t)ev->d;
    p[14] = (uint8_t)ev->c;
    p[15] = (uint8_t)(ev->c >> 8);
    p[16] = ev->b;
    p[17] = (uint8_t)ev->count;
    p[18] = (uint8_t)(ev->count >> 8);
    out_frame(&e->out.frames, EL_NODE_OUT, p, sizeof p);
}

/* A node's control-link v1 frame of `kind` whose payload is the event's time (8 bytes), its
 * `a`, `extra` more bytes, then its name (docs/vmcu.md). */
static void record_named(engine_t *e, const engine_node_t *n, uint8_t kind,
                         const vmcu_node_event_t *ev, const uint8_t *extra, size_t nextra)
{
    size_t name_len = ev->name ? strlen(ev->name) : 0;
    size_t at = out_begin(&e->out.frames, EL_NODE_OUT);
    size_t plen = 9 + nextra + name_len;
    uint8_t head[4] = {(uint8_t)n->index, kind, (uint8_t)plen, (uint8_t)(plen >> 8)};
    uint8_t body[9];
    for (unsigned i = 0; i < 8; i++)
        body[i] = (uint8_t)(ev->t_ns >> (8 * i));
    body[8] = ev->a;
    out_put(&e->out.frames, head, 4);
    out_put(&e->out.frames, body, sizeof body);
    if (nextra != 0)
        out_put(&e->out.frames, extra, nextra);
    if (name_len != 0)
        out_put(&e->out.frames, ev->name, name_len);
    out_end(&e->out.frames, at);
}

/* A node's reset in place, as the RESET_EVENT frame: its cause and RCON after it. */
static void record_reset(engine_t *e, const engine_node_t *n, const vmcu_node_event_t *ev)
{
    uint8_t rcon[2] = {(uint8_t)ev->c, (uint8_t)(ev->c >> 8)};
    record_named(e, n, LINK_RESET_EVENT, ev, rcon, sizeof rcon);
}

/* A torn access (the timed vmcu's finding), as the TORN frame: its kind and its text. */
static void record_torn(engine_t *e, const engine_node_t *n, const vmcu_node_event_t *ev)
{
    record_named(e, n, LINK_TORN, ev, NULL, 0);
}

/* ------------------------------------------------------------------ routing */

static void route_pin(engine_t *e, engine_node_t *n, const vmcu_node_event_t *ev, uint64_t E)
{
    int is_new;
    int num = node_pin_number(n, ev->name, &is_new);
    if (num < 0)
        return;
    if (is_new) {
        size_t at = out_begin(&e->out.frames, EL_PIN_NAME);
        uint8_t head[2] = {(uint8_t)n->index, (uint8_t)num};
        out_put(&e->out.frames, head, 2);
        out_put(&e->out.frames, ev->name, strlen(ev->name));
        out_end(&e->out.frames, at);
    }
    out_pin_t r = {.t = ev->t_ns, .node = (uint8_t)n->index, .pin = (uint8_t)num, .state = ev->a};
    out_put(&e->out.pins, &r, sizeof r);
    for (unsigned i = 0; i < e->nconds; i++) {
        cond_t *c = &e->conds[i];
        if (c->kind == COND_PIN && c->node == n->index && c->state == ev->a &&
            strcmp(c->name, ev->name) == 0)
            c->met = 1;
    }
    for (unsigned i = 0; i < e->nnets; i++) {
        net_t *net = &e->nets[i];
        if (net->src_node != n->index || strcmp(net->src_name, ev->name) != 0)
            continue;
        if (ev->a != VMCU_OUT_LOW && ev->a != VMCU_OUT_HIGH)
            continue; /* three-state or a peripheral's "driven": no level for the net */
        for (unsigned k = 0; k < net->nsinks; k++) {
            if (net->sink_emu[k]) {
                /* Emulators advance after every node of the quantum: the edge's own time. */
                mcemu_pin(&e->mcemu[net->sink_node[k]], net->sink_input[k], ev->t_ns,
                          ev->a == VMCU_OUT_HIGH);
                continue;
            }
            engine_node_t *s = &e->nodes[net->sink_node[k]];
            uint64_t t = s->index > n->index ? ev->t_ns : (ev->t_ns > E ? ev->t_ns : E);
            if (!s->dead)
                s->api->pin_input(net->sink_pin[k], t, ev->a == VMCU_OUT_HIGH);
        }
    }
    for (unsigned b = 0; b < e->nbuses; b++) {
        bus_t *bus = &e->buses[b];
        int s = bus_slave_of(bus, n->index);
        if (s >= 0 && bus->slave_tx_name[s] != NULL &&
            strcmp(ev->name, bus->slave_tx_name[s]) == 0)
            bus_tx_pin(e, bus, (unsigned)s, ev->t_ns, ev->a == VMCU_OUT_DRIVEN);
    }
}

static void route_shift(engine_t *e, engine_node_t *n, const vmcu_node_event_t *ev)
{
    __extension__ typedef unsigned __int128 u128;
    bus_byte_t by = {.start = ev->t_ns,
                     .done = (uint64_t)(((u128)(ev->t_cyc + ev->count) * 1000000000u) / n->fcy),
                     .byte = ev->b, .baud = n->fcy / (16u * ((uint32_t)ev->c + 1u))};
    void *uart = n->api->uart(ev->a);
    for (unsigned b = 0; b < e->nbuses; b++) {
        bus_t *bus = &e->buses[b];
        int s = bus_slave_of(bus, n->index);
        if (s >= 0 && bus->slave_uart[s] == uart) {
            by.sender = (uint8_t)s;
            bus_up_byte(bus, (unsigned)s, &by);
            return;
        }
        if (bus->master == n->index && bus->master_uart == uart) {
            by.sender = BUS_SENDER_MASTER;
            bus_down_byte(e, bus, &by);
            return;
        }
    }
    /* A UART on no bus: its bytes are only reported (sender: the UART's number). */
    by.sender = ev->a;
    out_uart_t r = {.start = by.start, .done = by.done, .bus = BUS_NONE, .sender = ev->a,
                    .byte = ev->b, .node = (uint8_t)n->index};
    out_put(&e->out.uart, &r, sizeof r);
}

static void drain_node(engine_t *e, engine_node_t *n, uint64_t E)
{
    vmcu_node_event_t buf[EVENT_CHUNK];
    size_t total = n->api->event_count();
    for (size_t from = 0; from < total;) {
        size_t got = n->api->events(buf, EVENT_CHUNK, from);
        for (size_t i = 0; i < got; i++) {
            const vmcu_node_event_t *ev = &buf[i];
            switch (ev->type) {
            case VMCU_EV_PIN:
                route_pin(e, n, ev, E);
                break;
            case VMCU_EV_UART_SHIFT:
                route_shift(e, n, ev);
                break;
            case VMCU_EV_PWM: {
                out_pwm_t r = {.t = ev->t_ns, .node = (uint8_t)n->index, .channel = ev->a,
                               .flags = ev->b, .pdc = ev->c, .ptper = ev->d};
                out_put(&e->out.pwm, &r, sizeof r);
                break;
            }
            case VMCU_EV_TRAP:
            case VMCU_EV_HANG:
                record_fatal(e, n, ev);
                break;
            case VMCU_EV_I2C:
                record_i2c(e, n, ev);
                break;
            case VMCU_EV_RESET:
                record_reset(e, n, ev);
                break;
            case VMCU_EV_TORN:
                record_torn(e, n, ev);
                break;
            default:
                break; /* UART_TX: the byte went out with its SHIFT */
            }
        }
        from += got;
        if (got == 0)
            break;
    }
    n->api->events_clear();
    size_t alen;
    const uint8_t *ans = n->api->answers(&alen);
    if (alen) {
        size_t at = out_begin(&e->out.frames, EL_NODE_OUT);
        uint8_t nd = (uint8_t)n->index;
        out_put(&e->out.frames, &nd, 1);
        out_put(&e->out.frames, ans, alen);
        out_end(&e->out.frames, at);
        n->api->answers_clear();
    }
}

/* ------------------------------------------------------------------ components */

static void step_plants(engine_t *e, uint64_t B)
{
    if (B % NS_PER_MS != 0)
        return;
    int64_t window = (int64_t)(B / NS_PER_MS);
    for (unsigned i = 0; i < e->nplants; i++) {
        plant_t *pl = &e->plants[i];
        engine_node_t *n = &e->nodes[pl->node];
        if (n->dead)
            continue;
        uint16_t pdc = 0, ptper = 0;
        uint8_t flags = 0;
        double duty = 0.5; /* locked anti-phase: 50 % is 0 V */
        if (n->api->pwm(pl->pwm_channel, &pdc, &ptper, &flags) == 0 && (flags & 1) &&
            (flags & 6)) {
            duty = (double)pdc / (2.0 * ((double)ptper + 1));
            duty = duty < 1.0 ? duty : 1.0;
        }
        int hb = pl->hbridge_pin != NULL && n->api->pin_state(pl->hbridge_pin) == VMCU_OUT_HIGH;
        int32_t counts = plant_window(pl, window, duty, hb);
        if (counts != 0)
            n->api->encoder(pl->encoder_channel, B, counts, NS_PER_MS);
        int32_t code = (int32_t)(pl->volts / ADC_STEP_V);
        if (code != pl->last_code) {
            pl->last_code = code;
            n->api->analog(pl->adc_channel, B, (int32_t)nearbyint(pl->volts * 1e6));
        }
        pl->stepped_at = B;
        if (e->observe_plants)
            engine_record_plant(e, pl);
    }
}

void engine_record_plant(engine_t *e, const plant_t *pl)
{
    out_plant_t r = {.t = pl->stepped_at, .node = (uint8_t)pl->node,
                     .hbridge = (uint8_t)pl->hbridge,
                     .has_load = (uint8_t)pl->p.has_load_resistance, .counts = pl->counts,
                     .duty = pl->duty, .load_ohm = pl->p.load_resistance_ohm, .w = pl->s.w,
                     .position_counts = pl->s.position_counts, .current_a = pl->s.current_a,
                     .mean_current_a = pl->s.mean_current_a, .voltage_v = pl->s.voltage_v,
                     .volts = pl->volts, .counts_in = pl->counts_in,
                     .counts_out = pl->counts_out};
    out_put(&e->out.plant, &r, sizeof r);
}

static void step_heartbeat(engine_t *e, uint64_t E)
{
    heartbeat_t *hb = &e->hb;
    uint64_t rise, fall;
    while (heartbeat_next(hb, E, &rise, &fall)) {
        for (unsigned i = 0; i < hb->nsinks; i++) {
            engine_node_t *n = &e->nodes[hb->sink_node[i]];
            if (n->dead)
                continue;
            n->api->pin_input(hb->sink_pin[i], rise, 1);
            n->api->pin_input(hb->sink_pin[i], fall, 0);
        }
    }
}

/* ------------------------------------------------------------------ emulators */

/* An emulator's byte goes on its bus's return wire like a node slave's (merged, checked for
 * contention and delivered to the master when the bus is settled). */
static void emu_byte(void *ctx, mcemu_t *m, const bus_byte_t *b)
{
    engine_t *e = ctx;
    bus_byte_t x = *b;
    x.sender = (uint8_t)m->slave;
    bus_up_byte(&e->buses[m->bus], m->slave, &x);
}

static void emu_drive(void *ctx, mcemu_t *m, uint64_t t, int driven)
{
    engine_t *e = ctx;
    bus_tx_pin(e, &e->buses[m->bus], m->slave, t, driven);
}

static void emu_note(void *ctx, mcemu_t *m, uint64_t t, const char *text)
{
    engine_note(ctx, t, 0xFF, "%s: %s", m->name, text);
}

int engine_add_mcemu(engine_t *e, const char *name, unsigned bus, const mcemu_params_t *p,
                     char *err, size_t errcap)
{
    if (e->nmcemu == ENGINE_MAX_MCEMU) {
        snprintf(err, errcap, "a bench has at most %d emulators", ENGINE_MAX_MCEMU);
        return -1;
    }
    if (bus >= e->nbuses || e->buses[bus].master == BUS_MASTER_HOST) {
        snprintf(err, errcap, "bus %u: an emulator needs a bus whose master is a node", bus);
        return -1;
    }
    bus_t *b = &e->buses[bus];
    if (b->nslaves == BUS_MAX_SLAVES) {
        snprintf(err, errcap, "bus %u has %d slaves already", bus, BUS_MAX_SLAVES);
        return -1;
    }
    unsigned i = e->nmcemu;
    mcemu_out_t out = {.byte = emu_byte, .drive = emu_drive, .note = emu_note, .ctx = e};
    mcemu_params_t q = *p;
    q.baud = b->baud;
    mcemu_init(&e->mcemu[i], name, &q, &out);
    e->mcemu[i].index = i;
    e->mcemu[i].bus = bus;
    e->mcemu[i].slave = b->nslaves;
    b->slave_node[b->nslaves] = BUS_NODE_MCEMU + i;
    b->slave_uart[b->nslaves] = NULL;
    b->slave_tx_pin[b->nslaves] = NULL;
    b->slave_tx_name[b->nslaves] = NULL;
    b->nslaves++;
    return (int)e->nmcemu++;
}

void engine_advance_mcemus(engine_t *e, uint64_t to)
{
    for (unsigned i = 0; i < e->nmcemu; i++)
        mcemu_advance(&e->mcemu[i], to);
}

/* ------------------------------------------------------------------ the loop */

static void quantum(engine_t *e, uint64_t B, uint64_t E)
{
    step_plants(e, B);
    /* The emulators' window at B, which the robot takes their wheels' travel from as it
     * takes the plants': already processed when the last quantum ended at B (a no-op then),
     * kept so that the robot can never read a window not processed yet. */
    engine_advance_mcemus(e, B);
    if (e->has_robot)
        robot_window(e, B); /* after the plants: it takes their rotation in this window */
    if (e->has_hb)
        step_heartbeat(e, E);
    if (e->has_host)
        host_plan(e, &e->host, B, E);
    for (unsigned i = 0; i < e->nnodes; i++) {
        engine_node_t *n = &e->nodes[i];
        if (n->dead)
            continue;
        node_run(n, E);
        drain_node(e, n, E);
        if (n->dead) {
            e->died = 1;
            engine_note(e, n->api->now_ns(), n->index, "%s died: %s", n->name,
                        n->exit_code == VMCU_EXIT_HANG ? "hang" : "trap");
        }
    }
    /* Every node has run to E: the emulators know every input up to E, and what they start
     * on the return wire by E goes out with the bytes of the node slaves. */
    engine_advance_mcemus(e, E);
    for (unsigned b = 0; b < e->nbuses; b++)
        bus_settle(e, &e->buses[b], E);
}

void engine_start(engine_t *e)
{
    for (unsigned i = 0; i < e->nnodes; i++) {
        engine_node_t *n = &e->nodes[i];
        node_run(n, 0);
        drain_node(e, n, 0);
        if (n->dead)
            e->died = 1;
    }
    engine_advance_mcemus(e, 0);
    e->now = 0;
    e->started = 1;
}

static int any_met(engine_t *e, uint64_t E, uint64_t check)
{
    int boundary = check == 0 || E % check == 0;
    if (!boundary)
        return 0;
    if (e->has_var_conds)
        check_vars(e);
    for (unsigned i = 0; i < e->nconds; i++)
        if (e->conds[i].met)
            return 1;
    return 0;
}

int engine_run(engine_t *e, uint64_t until, uint64_t check)
{
    if (e->died)
        return SYNC_DIED;
    while (e->now < until) {
        uint64_t B = e->now;
        uint64_t E = (B / e->quantum + 1) * e->quantum;
        if (E > until)
            E = until;
        quantum(e, B, E);
        e->now = E;
        if (e->died)
            return SYNC_DIED;
        if (e->nconds && any_met(e, E, check))
            return SYNC_COND;
    }
    return SYNC_TIME;
}
