/*
 * The decoder around the firmware's own receiver: it feeds bytes, line faults and 1 ms ticks
 * to proto_rx_* (and in node mode proto_dispatch) and turns the results into events with the
 * offsets and times of docs/protocol.md ("Event offsets", timed input).
 */
#ifndef DECODE_SESSION_H
#define DECODE_SESSION_H

#include <stddef.h>
#include <stdint.h>

#include "event_writer.h"
#include "proto.h"

typedef struct {
    proto_rx_t rx;
    uint8_t rx_data[PROTO_MAX_DATA];
    event_writer_t *out;
    const proto_command_t *table; /* NULL: sniffer, every framed packet is an event */
    uint8_t count;
    uint8_t node_id;
    uint64_t offset;      /* bytes the line has delivered so far */
    uint64_t at;          /* offset of the open packet's '@' */
    uint64_t now_us;      /* time of the input being applied */
    uint64_t ticks_done;  /* ticks 1..ticks_done (at k * PROTO_TICK_US) are applied */
} decode_session_t;

/* Largest t_us accepted, so that tick arithmetic cannot overflow. */
#define DECODE_MAX_T_US 1000000000000000000ULL

/* Start a session at offset 0 and time 0. table == NULL decodes as a sniffer; otherwise as
 * the node node_id with that command table (layer 4), whose receiver keeps data_size bytes of
 * request data (the node's rx_data_size; a sniffer keeps PROTO_MAX_DATA). */
void decode_session_init(decode_session_t *s, event_writer_t *out,
                         const proto_command_t *table, uint8_t count, uint8_t node_id,
                         uint8_t data_size);
/* Bytes delivered by the line. */
void decode_bytes(decode_session_t *s, const uint8_t *b, size_t n);
/* One byte received with a framing error: dropped, but it has an offset. */
void decode_framing_byte(decode_session_t *s);
/* A fault between bytes (ST_OVERRUN, ST_RX_QUEUE_OVERFLOW). */
void decode_fault(decode_session_t *s, int8_t code);
/* Time passes to t_us (>= the current time): every tick at or before t_us not yet applied
 * is applied, in order. */
void decode_advance(decode_session_t *s, uint64_t t_us);

#endif /* DECODE_SESSION_H */
