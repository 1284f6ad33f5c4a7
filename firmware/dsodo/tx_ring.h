/*
 * A transmit ring between the main loop (producer, whole packets) and a port's TX interrupt
 * (consumer, one byte at a time), over storage the port sizes (docs/dsodo.md "Memory
 * budget"). Each index has one writer, so no critical section is needed; a packet is
 * published only once all of it is in. A packet that does not fit whole is not stored at all
 * (the put returns 0): the receiving side never sees a cut packet. The ISR side is inline, so
 * the TX interrupts call no function (one frame less on the stack).
 */
#ifndef TX_RING_H
#define TX_RING_H

#include <stdint.h>

typedef struct {
    uint8_t *buf;              /* size bytes; the ring holds size - 1 */
    uint8_t size;              /* 2 .. 255 */
    volatile uint8_t head;     /* next write; written only by the main loop */
    volatile uint8_t tail;     /* next read; written only by the ISR */
} tx_ring_t;

/* Empty the ring over buf[size] (before its ISR is enabled). */
void tx_ring_init(tx_ring_t *r, uint8_t *buf, uint8_t size);
/* Main loop: bytes that fit now. */
uint8_t tx_ring_room(const tx_ring_t *r);
/* Main loop: append n bytes, all or nothing; 1 if stored. */
uint8_t tx_ring_put(tx_ring_t *r, const uint8_t *data, uint8_t n);
/* Main loop: append the packet '@' id cmd len data checksum (proto_encode's bytes, written
 * straight into the ring), all or nothing; 1 if stored. */
uint8_t tx_ring_put_packet(tx_ring_t *r, uint8_t id, uint8_t cmd, const uint8_t *data,
                           uint8_t n);
/* ISR: take the oldest byte; 0 when empty. */
static inline uint8_t tx_ring_get(tx_ring_t *r, uint8_t *b)
{
    uint8_t tail = r->tail;
    if (tail == r->head) {
        return 0;
    }
    *b = r->buf[tail];
    tail++;
    r->tail = tail == r->size ? 0u : tail;
    return 1;
}
/* Nothing left to send. */
static inline uint8_t tx_ring_empty(const tx_ring_t *r)
{
    return (uint8_t)(r->tail == r->head);
}

#endif /* TX_RING_H */
