#include "host.h"

#include <string.h>

#include "engine.h"

#define NEVER UINT64_MAX
#define POLL_SEQ_BASE 0x80000000u
#define SENDING_MAX (sizeof ((host_t *)0)->sending / sizeof ((host_t *)0)->sending[0])

static uint64_t max64(uint64_t a, uint64_t b)
{
    return a > b ? a : b;
}

/* Line time of n bytes, 8N1 (as hil/emulators/supervisor_bus.py: n * 10 s / baud, floor). */
static uint64_t byte_ns(const host_t *h, unsigned n)
{
    return (uint64_t)n * 10u * 1000000000u / h->baud;
}

void host_line_fault(host_t *h, unsigned line, uint32_t drop_ppm, uint64_t seed)
{
    host_line_t *l = &h->lines[line];
    l->drop_ppm = drop_ppm;
    l->drop_rng = seed;
}

/* splitmix64: the next of a seeded sequence, uniform over 64 bits. */
static uint64_t next_random(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* The bytes of a transaction into one slave's UART; a faulty receiver (drop_ppm) loses some
 * of them, the others arrive at their times on the wire. */
static void deliver(host_t *h, host_line_t *l, engine_node_t *n, void *uart, uint64_t ts,
                    const uint8_t *bytes, unsigned count)
{
    if (l == NULL || l->drop_ppm == 0) {
        n->api->uart_rx(uart, ts, bytes, NULL, count, h->baud);
        return;
    }
    unsigned from = 0;
    for (unsigned k = 0; k <= count; k++) {
        int lost = k < count && next_random(&l->drop_rng) % 1000000u < l->drop_ppm;
        if (k < count && !lost)
            continue;
        if (k > from)
            n->api->uart_rx(uart, ts + byte_ns(h, from), bytes + from, NULL, k - from, h->baud);
        if (lost)
            l->dropped++;
        from = k + 1;
    }
}

int host_submit(host_t *h, const host_txn_t *t, int front)
{
    if (h->qcount == HOST_QUEUE)
        return -1;
    if (front) {
        h->qhead = (h->qhead + HOST_QUEUE - 1) % HOST_QUEUE;
        h->queue[h->qhead] = *t;
    } else {
        h->queue[(h->qhead + h->qcount) % HOST_QUEUE] = *t;
    }
    h->qcount++;
    return 0;
}

void host_set_pin(engine_t *e, host_t *h, unsigned line, int which, uint64_t t, int level)
{
    host_line_t *l = &h->lines[line];
    void *pin = which == HOST_PIN_CS ? l->cs_pin : l->txen_pin;
    const bus_t *b = &e->buses[h->bus];
    engine_node_t *n = &e->nodes[b->slave_node[line]];
    if (pin != NULL && !n->dead)
        n->api->pin_input(pin, t, level);
    if (which == HOST_PIN_CS) {
        l->cs = (uint8_t)level;
    } else {
        l->txen = (uint8_t)level;
        if (!level)
            h->enable_free = max64(h->enable_free, t + h->enable_guard_ns);
    }
    engine_record_host_pin(e, t, line, which, level);
}

static void start(engine_t *e, host_t *h, const host_txn_t *src, uint64_t at)
{
    host_txn_t t = *src;
    uint64_t ts = max64(at, h->line_free);
    if (t.reply && t.mc < h->nlines) {
        for (unsigned i = 0; i < h->nlines; i++)
            if (i != t.mc && h->lines[i].txen)
                host_set_pin(e, h, i, HOST_PIN_TXEN, ts, 0);
        if (!h->lines[t.mc].txen)
            host_set_pin(e, h, t.mc, HOST_PIN_TXEN, max64(ts, h->enable_free), 1);
    }
    bus_t *b = &e->buses[h->bus];
    for (unsigned s = 0; s < b->nslaves; s++) {
        engine_node_t *n = &e->nodes[b->slave_node[s]];
        if (!n->dead)
            deliver(h, s < h->nlines ? &h->lines[s] : NULL, n, b->slave_uart[s], ts, t.bytes,
                    t.n);
    }
    for (unsigned k = 0; k < t.n; k++) {
        bus_byte_t by = {.start = ts + byte_ns(h, k), .done = ts + byte_ns(h, k + 1),
                         .sender = BUS_MASTER_HOST, .byte = t.bytes[k], .baud = h->baud};
        engine_record_byte(e, b, &by, BUS_MASTER_HOST);
    }
    t.sent = ts;
    t.end = ts + byte_ns(h, t.n);
    h->line_free = t.end;
    if (t.reply) {
        h->current = t;
        h->has_current = 1;
    } else if (h->nsending < SENDING_MAX) {
        h->sending[h->nsending++] = t;
    } else {
        engine_txn_done(e, &t, TXN_SENT, t.end, NULL);
    }
}

static void queue_polls(host_t *h)
{
    for (unsigned i = 0; i < h->nlines; i++) {
        host_line_t *l = &h->lines[i];
        if (!l->assigned)
            continue;
        int pending = h->has_current && h->current.poll && h->current.mc == i;
        for (unsigned k = 0; k < h->qcount && !pending; k++) {
            const host_txn_t *q = &h->queue[(h->qhead + k) % HOST_QUEUE];
            pending = q->poll && q->mc == i;
        }
        if (pending) {
            h->polls_skipped++; /* a poll still waiting from the last period is not doubled */
            continue;
        }
        host_txn_t t = {.seq = POLL_SEQ_BASE | h->poll_seq++, .mc = (uint8_t)i, .reply = 1,
                        .poll = 1, .id = l->id, .cmd = 'A',
                        .timeout_ms = h->reply_timeout_ms};
        t.n = proto_encode(t.bytes, l->id, 'A', NULL, 0);
        host_submit(h, &t, 0);
    }
}

static uint64_t start_time(const host_t *h, uint64_t from)
{
    if (h->has_current || h->qcount == 0)
        return NEVER;
    return max64(from, h->ready_at);
}

static uint64_t first_sent_end(const host_t *h, unsigned *which)
{
    uint64_t t = NEVER;
    for (unsigned i = 0; i < h->nsending; i++)
        if (h->sending[i].end < t) {
            t = h->sending[i].end;
            *which = i;
        }
    return t;
}

void host_plan(engine_t *e, host_t *h, uint64_t from, uint64_t to)
{
    for (;;) {
        unsigned which = 0;
        uint64_t t_done = first_sent_end(h, &which);
        uint64_t t_poll = h->polling ? max64(h->next_poll, from) : NEVER;
        uint64_t t_start = start_time(h, from);
        uint64_t t = t_done < t_poll ? t_done : t_poll;
        if (t_start < t)
            t = t_start;
        if (t >= to)
            return;
        if (t == t_done) {
            engine_txn_done(e, &h->sending[which], TXN_SENT, t_done, NULL);
            h->sending[which] = h->sending[--h->nsending];
        } else if (t == t_poll) {
            queue_polls(h);
            h->next_poll = t_poll + (uint64_t)h->poll_period_ms * NS_PER_MS;
        } else {
            /* Requests without a reply do not hold the wire: the next goes right after. */
            while (!h->has_current && h->qcount) {
                host_txn_t q = h->queue[h->qhead];
                h->qhead = (h->qhead + 1) % HOST_QUEUE;
                h->qcount--;
                start(e, h, &q, t);
            }
        }
    }
}

static void complete(engine_t *e, host_t *h, int status, uint64_t t, const proto_rx_t *reply)
{
    host_txn_t tr = h->current;
    h->has_current = 0;
    engine_txn_done(e, &tr, status, t, reply);
    uint64_t eff = t + h->turnaround_ns;
    if (tr.mc < h->nlines && h->lines[tr.mc].txen)
        host_set_pin(e, h, tr.mc, HOST_PIN_TXEN, eff, 0);
    h->ready_at = max64(h->ready_at, eff);
}

/* The reply timeout is counted by the supervisor's 1 ms tick: the first tick strictly after
 * the request's end plus the timeout (hil/emulators/supervisor_bus.py decides the same at the
 * end of its 1 ms windows). */
static uint64_t deadline_of(const host_txn_t *t)
{
    uint64_t d = t->end + (uint64_t)t->timeout_ms * NS_PER_MS;
    return (d / NS_PER_MS + 1) * NS_PER_MS;
}

static void timeouts_before(engine_t *e, host_t *h, uint64_t t, int inclusive)
{
    if (!h->has_current)
        return;
    uint64_t deadline = deadline_of(&h->current);
    if (deadline < t || (inclusive && deadline == t))
        complete(e, h, TXN_TIMEOUT, deadline, NULL);
}

void host_receive(engine_t *e, host_t *h, uint64_t done, uint8_t byte, uint8_t flags)
{
    (void)flags;
    timeouts_before(e, h, done, 0);
    while ((h->rx_ms + 1) * NS_PER_MS <= done) {
        proto_rx_tick(&h->rx);
        h->rx_ms++;
    }
    if (proto_rx_byte(&h->rx, byte) != PROTO_RX_PACKET)
        return;
    engine_packet_seen(e, h->bus, h->rx.id, h->rx.cmd);
    if (!h->has_current)
        return;
    if (h->rx.id == h->current.id && h->rx.cmd == h->current.cmd)
        complete(e, h, TXN_OK, done, &h->rx);
}

void host_observed(engine_t *e, host_t *h, uint64_t to)
{
    timeouts_before(e, h, to, 1);
}

uint64_t host_next(const host_t *h)
{
    unsigned which;
    uint64_t t = first_sent_end(h, &which);
    if (h->polling && h->next_poll < t)
        t = h->next_poll;
    uint64_t s = start_time(h, 0);
    return s < t ? s : t;
}
