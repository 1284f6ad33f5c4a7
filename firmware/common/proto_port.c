/*
 * One UART of a node: the ISR half queues bytes, line faults and ticks; the main-loop half
 * (proto_port_poll) runs layers 3 and 4 on them in arrival order and latches every error.
 */
#include "proto.h"

void proto_port_init(proto_port_t *p, uint8_t id, const proto_port_config_t *cfg,
                     volatile uint16_t *queue, uint16_t queue_size, uint8_t *data,
                     uint8_t data_size)
{
    proto_queue_init(&p->q, queue, queue_size);
    proto_rx_setup(&p->rx, data, data_size);
    p->cfg = cfg;
    p->ticks_counted = 0;
    p->ticks_applied = 0;
    p->id = id;
}

/* proto_port_isr_byte, _fault and _tick are inline (proto.h). */

static void port_latch(proto_port_t *p, int8_t code)
{
    if (code < 0) {
        proto_status_set(p->cfg->status, (int16_t)(code + p->cfg->status_offset));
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
        r = proto_dispatch(p->cfg->table, p->cfg->count, &p->rx);
    }
    port_latch(p, r);
}

void proto_port_poll_ready(proto_port_t *p, uint8_t (*ready)(void))
{
    uint16_t entry;
    uint8_t due;

    /* A loss comes out of the queue as a fault entry where it happened. The ticks below are
     * applied with the receiver idle when the port holds back (in IDLE a tick does nothing),
     * so a packet's timeout counts from when its first byte is taken. */
    for (;;) {
        if (ready != 0 && !proto_rx_open(&p->rx) && !ready()) {
            break;
        }
        if (!proto_queue_get(&p->q, &entry)) {
            break;
        }
        port_feed(p, entry);
    }
    due = (uint8_t)(p->ticks_counted - p->ticks_applied);
    p->ticks_applied = (uint8_t)(p->ticks_applied + due);
    while (due > 0) {
        port_latch(p, proto_rx_tick(&p->rx));
        due--;
    }
}
