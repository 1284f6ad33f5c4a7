/*
 * Layer 3: the receive state machine of docs/protocol.md. It frames every packet whatever
 * its ID (so a corrupt packet on the shared wire is flagged by every listener) and leaves
 * the addressing decision to the caller.
 *
 * The byte that reveals an error is consumed and the machine is IDLE again: there is no
 * back-tracking to look for a '@' inside the bad packet, which keeps the cost per byte
 * constant in the UART path.
 *
 * Framing does not depend on the data storage: a data byte beyond `cap` is summed and
 * counted, not stored (layer 4 refuses such a packet), so every listener frames the same
 * packets whatever it keeps of them.
 */
#include "proto.h"

void proto_rx_setup(proto_rx_t *rx, uint8_t *data, uint8_t cap)
{
    rx->data = data;
    rx->cap = cap > PROTO_MAX_DATA ? (uint8_t)PROTO_MAX_DATA : cap;
    proto_rx_init(rx);
}

void proto_rx_init(proto_rx_t *rx)
{
    rx->state = PROTO_RX_IDLE;
    rx->id = 0;
    rx->cmd = 0;
    rx->len = 0;
    rx->n = 0;
    rx->sum = 0;
    rx->ticks = 0;
}

int8_t proto_rx_byte(proto_rx_t *rx, uint8_t b)
{
    /* Any byte of an open packet restarts the silence count; in IDLE the count is unused. */
    rx->ticks = 0;

    switch (rx->state) {
    case PROTO_RX_ID:
        rx->id = b;
        rx->sum = (uint8_t)(rx->sum + b);
        rx->state = PROTO_RX_CMD;
        return PROTO_RX_NONE;

    case PROTO_RX_CMD:
        rx->cmd = b;
        rx->sum = (uint8_t)(rx->sum + b);
        rx->state = PROTO_RX_LEN;
        return PROTO_RX_NONE;

    case PROTO_RX_LEN:
        if (b == 0 || b > PROTO_MAX_RX_BUFF) {
            rx->state = PROTO_RX_IDLE;
            return ST_BUFFER_OVERFLOW;
        }
        rx->len = b;
        rx->sum = (uint8_t)(rx->sum + b);
        rx->state = (b == 1) ? PROTO_RX_CHECKSUM : PROTO_RX_DATA;
        return PROTO_RX_NONE;

    case PROTO_RX_DATA:
        if (rx->n < rx->cap) {
            rx->data[rx->n] = b;
        }
        rx->n++;
        rx->sum = (uint8_t)(rx->sum + b);
        if (rx->n == (uint8_t)(rx->len - 1u)) {
            rx->state = PROTO_RX_CHECKSUM;
        }
        return PROTO_RX_NONE;

    case PROTO_RX_CHECKSUM:
        rx->state = PROTO_RX_IDLE;
        return (b == rx->sum) ? PROTO_RX_PACKET : ST_CHECKSUM;

    default:
        /* IDLE, and any corrupted state value, which must not wedge the receiver. */
        rx->state = PROTO_RX_IDLE;
        if (b != PROTO_HEADER) {
            return ST_OUT_OF_SEQUENCE;
        }
        rx->sum = b;
        rx->n = 0;
        rx->state = PROTO_RX_ID;
        return PROTO_RX_NONE;
    }
}

int8_t proto_rx_tick(proto_rx_t *rx)
{
    if (rx->state == PROTO_RX_IDLE) {
        return PROTO_RX_NONE;
    }
    rx->ticks++;
    if (rx->ticks >= PROTO_RX_TIMEOUT_TICKS) {
        rx->state = PROTO_RX_IDLE;
        rx->ticks = 0;
        return ST_TIMEOUT;
    }
    return PROTO_RX_NONE;
}

int8_t proto_rx_fault(proto_rx_t *rx, int8_t code)
{
    rx->state = PROTO_RX_IDLE;
    rx->ticks = 0;
    return code;
}

uint8_t proto_rx_open(const proto_rx_t *rx)
{
    return (uint8_t)(rx->state != PROTO_RX_IDLE);
}

uint8_t proto_rx_whole(const proto_rx_t *rx)
{
    return (uint8_t)(rx->n <= rx->cap);
}

uint8_t proto_rx_for_node(const proto_rx_t *rx, uint8_t my_id)
{
    return (uint8_t)(rx->id == my_id || rx->id == PROTO_BROADCAST_ID);
}
