/*
 * The supervisor's side of a motor-controller bus, emulated by the engine when the bench has
 * no supervisor node (what hil/emulators/supervisor_bus.py does in wall time for a real
 * board): one transaction at a time on the shared wire, the TX enable of the controller that
 * must answer raised for its reply and every other one lowered, chip selects as the harness
 * sets them, the `A` poll of every assigned controller every 10 ms, replies framed with the
 * firmware's own receive state machine (firmware/common/proto_rx.c) and matched by ID and
 * command, a reply timeout.
 *
 * Timing (docs/engine.md): a transaction starts as soon as the wire is free and the host is
 * ready; what the host does because of something it observed (a reply complete, a timeout)
 * takes effect `turnaround_ns` after it, the time its main loop would need; the engine checks
 * that the turnaround is at least one quantum, which makes every host action exact.
 */
#ifndef ENGINE_HOST_H
#define ENGINE_HOST_H

#include <stdint.h>

#include "proto.h"

#define HOST_QUEUE 256
#define HOST_MAX_LINES 4
#define HOST_TX_MAX 2048

enum { HOST_PIN_CS = 0, HOST_PIN_TXEN = 1 };
enum { TXN_OK = 0, TXN_TIMEOUT = 1, TXN_SENT = 2 };

typedef struct {
    uint32_t seq;
    uint8_t mc;     /* slave whose TX is enabled for the reply; 0xFF none */
    uint8_t reply;  /* a reply is expected */
    uint8_t poll;   /* queued by the poll */
    uint8_t id, cmd; /* of the request (what a reply must match) */
    uint32_t timeout_ms;
    uint16_t n;
    uint8_t bytes[HOST_TX_MAX];
    uint64_t sent, end; /* first byte's start, last byte's end */
} host_txn_t;

typedef struct {
    uint8_t id;        /* the ID it answers to ('9' until assigned) */
    uint8_t assigned;  /* polled */
    uint8_t cs, txen;  /* levels driven now */
    void *cs_pin, *txen_pin;
    /* A faulty receiver on this controller (LINE_FAULT): each byte of the down wire is lost
     * with probability drop_ppm / 1e6 (seeded, deterministic); the wire still carries it. */
    uint32_t drop_ppm;
    uint64_t drop_rng;
    uint64_t dropped;
} host_line_t;

typedef struct host {
    unsigned bus;
    uint32_t baud;
    uint64_t turnaround_ns;
    uint64_t enable_guard_ns;
    uint32_t reply_timeout_ms;
    uint32_t poll_period_ms;
    int polling;
    uint64_t next_poll; /* ns */
    unsigned nlines;
    host_line_t lines[HOST_MAX_LINES];
    host_txn_t queue[HOST_QUEUE];
    unsigned qhead, qcount;
    host_txn_t current;   /* the reply transaction in flight */
    int has_current;
    host_txn_t sending[8]; /* requests without a reply still on the wire */
    unsigned nsending;
    uint64_t line_free;   /* the last byte sent has left the wire */
    uint64_t ready_at;    /* the host may start the next transaction from here */
    uint64_t enable_free; /* a TX enable may rise from here (the last one fell + guard) */
    uint32_t poll_seq;
    uint64_t polls_skipped;
    proto_rx_t rx;
    uint8_t rx_data[PROTO_MAX_DATA]; /* what rx keeps of a reply: all of it */
    uint64_t rx_ms;       /* ms ticks applied to rx */
} host_t;

struct engine;

/* A faulty receiver on line `line`: lose drop_ppm per million of the bytes sent to it from
 * now on (seeded); 0 mends it. */
void host_line_fault(host_t *h, unsigned line, uint32_t drop_ppm, uint64_t seed);
/* Queue a transaction (front: before the others). -1 if the queue is full. */
int host_submit(host_t *h, const host_txn_t *t, int front);
/* What the host does at its own initiative in [from, to): polls, starting transactions. */
void host_plan(struct engine *e, host_t *h, uint64_t from, uint64_t to);
/* A byte of the return wire, complete at `done` (final: every sender ran past it). */
void host_receive(struct engine *e, host_t *h, uint64_t done, uint8_t byte, uint8_t flags);
/* Everything observed up to `to` is in: decide the timeouts due by then. */
void host_observed(struct engine *e, host_t *h, uint64_t to);
/* Drive a chip select or TX enable of slave `line` at t (the harness's or the host's own). */
void host_set_pin(struct engine *e, host_t *h, unsigned line, int which, uint64_t t, int level);
/* The earliest time the host must act on its own (for the engine's idle skipping). */
uint64_t host_next(const host_t *h);

#endif /* ENGINE_HOST_H */
