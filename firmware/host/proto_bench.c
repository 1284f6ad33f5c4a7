/*
 * proto_bench: throughput of the firmware's receiver (proto_rx_byte) on the host, on two
 * streams built in memory by a seeded xorshift generator, so every run decodes the same
 * bytes. Each stream is decoded over and over for at least MIN_SECONDS of wall time; the
 * packets counted are printed (as a rate) and checked, so the work cannot be optimised
 * away.
 *
 * Output: one JSON line per stream,
 *   {"stream": "10-byte", "bytes": N, "seconds": S, "mb_per_s": X, "packets_per_s": Y}
 * with MB = 10^6 bytes.
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "proto.h"

#define MIN_SECONDS 0.5
#define STREAM_BYTES (1u << 20)

typedef struct {
    uint32_t state;
} xorshift_t;

static uint32_t xorshift_next(xorshift_t *r)
{
    uint32_t x = r->state;

    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    r->state = x;
    return x;
}

static uint32_t below(xorshift_t *r, uint32_t n)
{
    return xorshift_next(r) % n;
}

typedef struct {
    uint8_t *bytes;
    size_t len;
    size_t cap;
    unsigned long packets; /* packets written intact */
} stream_t;

static void append_packet(stream_t *s, xorshift_t *r, uint8_t id, uint8_t cmd, uint8_t n)
{
    uint8_t data[PROTO_MAX_DATA];
    uint8_t i;

    for (i = 0; i < n; i++) {
        data[i] = (uint8_t)xorshift_next(r);
    }
    s->len += proto_encode(s->bytes + s->len, id, cmd, data, n);
    s->packets++;
}

static int stream_full(const stream_t *s)
{
    return s->cap - s->len < PROTO_MAX_PACKET;
}

/* (a) back-to-back 10-byte packets: 5 data bytes each. */
static void build_ten_byte(stream_t *s, xorshift_t *r)
{
    while (!stream_full(s)) {
        append_packet(s, r, (uint8_t)('1' + below(r, 2)), (uint8_t)('A' + below(r, 26)), 5);
    }
}

/* (b) a 10 ms cycle of the real bus: the supervisor polls both controllers with A, and
 * they reply with 8 bytes; now and then a setpoint, a status or speed read, new gains. */
static void build_mixed(stream_t *s, xorshift_t *r)
{
    while (!stream_full(s)) {
        uint8_t id = (uint8_t)('1' + below(r, 2));
        uint32_t pick = below(r, 100);

        if (pick < 40) {
            append_packet(s, r, id, 'A', 0);
            if (!stream_full(s)) {
                append_packet(s, r, id, 'A', 8);
            }
        } else if (pick < 60) {
            append_packet(s, r, id, 'W', 2);
        } else if (pick < 70) {
            append_packet(s, r, id, 'V', 0);
            if (!stream_full(s)) {
                append_packet(s, r, id, 'V', 2);
            }
        } else if (pick < 80) {
            append_packet(s, r, id, 'C', 0);
            if (!stream_full(s)) {
                append_packet(s, r, id, 'C', 2);
            }
        } else if (pick < 95) {
            append_packet(s, r, id, 'e', 0);
            if (!stream_full(s)) {
                append_packet(s, r, id, 'e', 2);
            }
        } else if (pick < 98) {
            append_packet(s, r, PROTO_BROADCAST_ID, 'K', 6);
        } else {
            append_packet(s, r, PROTO_BROADCAST_ID, 'L', 4);
        }
    }
}

/* About 0.1 % of the bytes replaced by noise (line errors). */
static void corrupt(stream_t *s, xorshift_t *r)
{
    size_t i;

    for (i = 0; i < s->len; i++) {
        if (below(r, 1000) == 0) {
            s->bytes[i] ^= (uint8_t)(1u + below(r, 255));
        }
    }
}

static double now_seconds(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

typedef struct {
    unsigned long long bytes;
    unsigned long long packets;
    unsigned long long errors;
    unsigned long long passes;
    double seconds;
} result_t;

static void run(const stream_t *s, result_t *res)
{
    static proto_rx_t rx;
    static uint8_t rx_data[PROTO_MAX_DATA];
    double start;

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    res->bytes = 0;
    res->packets = 0;
    res->errors = 0;
    res->passes = 0;
    start = now_seconds();
    do {
        size_t i;

        for (i = 0; i < s->len; i++) {
            int8_t r = proto_rx_byte(&rx, s->bytes[i]);

            res->packets += (r == PROTO_RX_PACKET);
            res->errors += (r < 0);
        }
        res->bytes += s->len;
        res->passes++;
        res->seconds = now_seconds() - start;
    } while (res->seconds < MIN_SECONDS);
}

static void report(const char *name, const result_t *res)
{
    printf("{\"stream\": \"%s\", \"bytes\": %llu, \"seconds\": %.3f, \"mb_per_s\": %.1f, "
           "\"packets_per_s\": %.0f}\n",
           name, res->bytes, res->seconds, (double)res->bytes / res->seconds / 1e6,
           (double)res->packets / res->seconds);
}

int main(void)
{
    stream_t ten = {NULL, 0, STREAM_BYTES, 0};
    stream_t mixed = {NULL, 0, STREAM_BYTES, 0};
    xorshift_t r = {0x2545f491u};
    result_t res;
    int rc = 0;

    ten.bytes = malloc(ten.cap);
    mixed.bytes = malloc(mixed.cap);
    if (ten.bytes == NULL || mixed.bytes == NULL) {
        fprintf(stderr, "proto_bench: out of memory\n");
        return 1;
    }
    build_ten_byte(&ten, &r);
    build_mixed(&mixed, &r);
    corrupt(&mixed, &r);

    run(&ten, &res);
    report("10-byte", &res);
    /* Every packet of the clean stream must be found: a cheap proof of the decoding. */
    if (res.packets != ten.packets * res.passes || res.errors != 0) {
        fprintf(stderr, "proto_bench: 10-byte stream: %llu packets, %llu errors; expected "
                "%llu packets, 0 errors\n", res.packets, res.errors,
                (unsigned long long)ten.packets * res.passes);
        rc = 1;
    }

    run(&mixed, &res);
    report("mixed", &res);
    if (res.packets == 0 || res.errors == 0 || res.packets > mixed.packets * res.passes) {
        fprintf(stderr, "proto_bench: mixed stream: implausible %llu packets, %llu errors\n",
                res.packets, res.errors);
        rc = 1;
    }
    free(ten.bytes);
    free(mixed.bytes);
    return rc;
}
