/*
 * One UART of a node: the ISR half queues bytes, line faults and ticks; the main-loop half
 * (proto_port_poll) runs layers 3 and 4 on them in arrival order and latches every error.
 */
#include "proto.h"

void proto_port_init(proto_port_t *p, uint8_t id, const proto_command_t *table, uint8_t count,
                     int16_t status_offset, proto_status_t *status, volatile uint16_t *queue,
                     uint16_t queue_size, uint8_t *data, uint8_t data_size)
{
    proto_queue_init(&p->q, queue, queue_size);
    proto_rx_setup(&p->rx, data, data_size);
    p->ticks_counted = 0;
    p->ticks_applied = 0;
    p->id = id;
    p->table = table;
    p->count = count;
    p->status_offset = status_offset;
    p->status = status;
}

/* A full queue loses the entry; the queue itself remembers where (proto_queue.c) and hands
 * the loss to proto_port_poll as an rx_queue_overflow fault in its place. */
void proto_port_isr_byte(proto_port_t *p, uint8_t b)
{
    (void)proto_queue_put(&p->q, b);
}

void proto_port_isr_fault(proto_port_t *p, int8_t code)
{
    (void)proto_queue_put(&p->q, PROTO_Q_FAULT_ENTRY(code));
}

void proto_port_isr_tick(proto_port_t *p)
{
    /* Free-running: wraps after 256 ticks, far beyond any main-loop latency that leaves the
     * queue intact. */
    p->ticks_counted++;
}

static void port_latch(proto_port_t *p, int8_t code)
{
    if (code < 0) {
        proto_status_set(p->status, (int16_t)(code + p->status_offset));
    }
}

static void port_feed(proto_port_t *p, uint16_t entry)
{
    int8_t r;

    if (entry & PROTO_Q_FAULT) {
        r = proto_rx_fault(&p->rx, (int8_t)(uint8_t)entry);
    } else {
        r = proto_rx_byte(&p->rx, (uint8_t)entry);
    }
    if (r == PROTO_RX_PACKET) {
        if (!proto_rx_for_node(&p->rx, p->id)) {
            return; /* framed and verified, addressed to the other controller */
        }
        r = proto_dispatch(p->table, p->count, &p->rx);
    }
    port_latch(p, r);
}

void proto_port_poll(proto_port_t *p)
{
    uint16_t entry;
    uint8_t due;

    /* A loss comes out of the queue as a fault entry where it happened. */
    while (proto_queue_get(&p->q, &entry)) {
        port_feed(p, entry);
    }
    due = (uint8_t)(p->ticks_counted - p->ticks_applied);
    p->ticks_applied = (uint8_t)(p->ticks_applied + due);
    while (due > 0) {
        port_latch(p, proto_rx_tick(&p->rx));
        due--;
    }
}
