/* Layer 3 (and 4 in node mode) of the decoder, with event offsets and times. */
#include "decode_session.h"

void decode_session_init(decode_session_t *s, event_writer_t *out,
                         const proto_command_t *table, uint8_t count, uint8_t node_id,
                         uint8_t data_size)
{
    proto_rx_setup(&s->rx, s->rx_data, table == NULL ? (uint8_t)PROTO_MAX_DATA : data_size);
    s->out = out;
    s->table = table;
    s->count = count;
    s->node_id = node_id;
    s->offset = 0;
    s->at = 0;
    s->now_us = 0;
    s->ticks_done = 0;
}

static void packet_done(decode_session_t *s)
{
    const proto_rx_t *rx = &s->rx;
    int8_t r;

    if (s->table != NULL) {
        if (!proto_rx_for_node(rx, s->node_id)) {
            return; /* a node drops other nodes' packets silently */
        }
        r = proto_dispatch(s->table, s->count, rx);
        if (r != ST_OK) {
            event_error(s->out, s->at, s->now_us, r);
            return;
        }
    }
    event_packet(s->out, s->at, s->now_us, rx->id, rx->cmd, rx->data, rx->n);
}

void decode_bytes(decode_session_t *s, const uint8_t *b, size_t n)
{
    size_t i;

    for (i = 0; i < n; i++) {
        int8_t r = proto_rx_byte(&s->rx, b[i]);

        if (r == PROTO_RX_NONE) {
            /* PROTO_RX_ID is entered only by the '@' that opens a packet. */
            if (s->rx.state == PROTO_RX_ID) {
                s->at = s->offset + i;
            }
        } else if (r == PROTO_RX_PACKET) {
            packet_done(s);
        } else {
            /* -1, -5 and -8 are all revealed by this very byte. */
            event_error(s->out, s->offset + i, s->now_us, r);
        }
    }
    s->offset += n;
}

void decode_framing_byte(decode_session_t *s)
{
    event_error(s->out, s->offset, s->now_us, proto_rx_fault(&s->rx, ST_FRAMING));
    s->offset++;
}

void decode_fault(decode_session_t *s, int8_t code)
{
    event_error(s->out, s->offset, s->now_us, proto_rx_fault(&s->rx, code));
}

void decode_advance(decode_session_t *s, uint64_t t_us)
{
    uint64_t last_due = t_us / PROTO_TICK_US;

    while (s->ticks_done < last_due) {
        int8_t r;

        if (!proto_rx_open(&s->rx)) {
            /* Ticks do nothing in IDLE: skip them all at once (t_us may be days away). */
            s->ticks_done = last_due;
            break;
        }
        s->ticks_done++;
        r = proto_rx_tick(&s->rx);
        if (r < 0) {
            event_error(s->out, s->at, s->ticks_done * PROTO_TICK_US, r);
        }
    }
    s->now_us = t_us;
}
