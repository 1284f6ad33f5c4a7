#include "tx_ring.h"

#include "proto.h"

void tx_ring_init(tx_ring_t *r, uint8_t *buf, uint8_t size)
{
    r->buf = buf;
    r->size = size;
    r->head = 0;
    r->tail = 0;
}

uint8_t tx_ring_room(const tx_ring_t *r)
{
    uint8_t head = r->head;
    uint8_t tail = r->tail;
    uint8_t used = (uint8_t)(head >= tail ? head - tail : r->size - (tail - head));
    return (uint8_t)(r->size - 1u - used);
}

/* The next index after i (any size: no mask). */
static uint8_t next(const tx_ring_t *r, uint8_t i)
{
    i++;
    return i == r->size ? 0u : i;
}

uint8_t tx_ring_put(tx_ring_t *r, const uint8_t *data, uint8_t n)
{
    uint8_t head = r->head;
    uint8_t i;

    if (n > tx_ring_room(r)) {
        return 0;
    }
    for (i = 0; i < n; i++) {
        r->buf[head] = data[i];
        head = next(r, head);
    }
    r->head = head; /* published whole */
    return 1;
}

uint8_t tx_ring_put_packet(tx_ring_t *r, uint8_t id, uint8_t cmd, const uint8_t *data,
                           uint8_t n)
{
    uint8_t head = r->head;
    uint8_t head_bytes[4];
    uint8_t sum = 0;
    uint8_t i;

    if (n > PROTO_MAX_DATA || (uint16_t)n + 5u > tx_ring_room(r)) {
        return 0;
    }
    head_bytes[0] = PROTO_HEADER;
    head_bytes[1] = id;
    head_bytes[2] = cmd;
    head_bytes[3] = (uint8_t)(n + 1u); /* CmdLen counts the checksum */
    for (i = 0; i < 4u; i++) {
        r->buf[head] = head_bytes[i];
        sum = (uint8_t)(sum + head_bytes[i]);
        head = next(r, head);
    }
    for (i = 0; i < n; i++) {
        r->buf[head] = data[i];
        sum = (uint8_t)(sum + data[i]);
        head = next(r, head);
    }
    r->buf[head] = sum;
    r->head = next(r, head); /* published whole */
    return 1;
}
