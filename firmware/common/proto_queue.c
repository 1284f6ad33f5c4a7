/*
 * Layer 2: the circular RX queue between the UART RX ISR (producer) and the main loop
 * (consumer), over storage the node sizes. One slot stays free so that head == tail means
 * empty without a shared count: each index is written by one side only, and a byte store is
 * atomic on the dsPIC, so no interrupt masking is needed.
 *
 * A full queue loses the entry. The producer remembers where the first loss happened
 * (lost_at, then lost); the consumer reports it when its read index gets there, as one
 * rx_queue_overflow fault entry, and only then clears `lost` (lost_at is valid once lost is
 * seen set, and the producer does not touch either while lost is set).
 */
#include "proto.h"

void proto_queue_init(proto_queue_t *q, volatile uint16_t *storage, uint16_t size)
{
    q->entry = storage;
    q->mask = (uint8_t)(size - 1u);
    q->head = 0;
    q->tail = 0;
    q->lost_at = 0;
    q->lost = 0;
}

/* proto_queue_put and proto_queue_full are inline (proto.h). */

uint8_t proto_queue_get(proto_queue_t *q, uint16_t *entry)
{
    uint8_t tail = q->tail;

    /* The loss happened after every entry that was in the queue when it filled up and before
     * those the producer queued once this side made room (`lost` is read first). */
    if (q->lost && tail == q->lost_at) {
        q->lost = 0;
        *entry = PROTO_Q_FAULT_ENTRY(ST_RX_QUEUE_OVERFLOW);
        return 1;
    }
    if (tail == q->head) {
        return 0;
    }
    *entry = q->entry[tail];
    q->tail = (uint8_t)((tail + 1u) & q->mask);
    return 1;
}
