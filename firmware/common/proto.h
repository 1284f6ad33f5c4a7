/*
 * The dsNavCon packet protocol, firmware side: encoder, layer-2 queue, layer-3 receive
 * state machine, layer-4 dispatch and the latched status. Specification: docs/protocol.md.
 *
 * Firmware code: no dynamic memory, no stdio, fixed buffers, 16-bit friendly. The same
 * files build with XC16 for the dsPIC30F and with gcc for the host.
 */
#ifndef PROTO_H
#define PROTO_H

#include <stdint.h>

#include "proto_catalog.h"

/* ------------------------------------------------------------------ byte order */

/* Store a 16-bit value big-endian. */
void proto_put_u16(uint8_t *p, uint16_t v);
/* Store a 32-bit value big-endian. */
void proto_put_u32(uint8_t *p, uint32_t v);
/* Load a big-endian signed 16-bit value. */
int16_t proto_get_i16(const uint8_t *p);
/* Load a big-endian signed 32-bit value. */
int32_t proto_get_i32(const uint8_t *p);

/* ------------------------------------------------------------------ encoder */

/* Build '@' id cmd len data checksum into out (n + 5 bytes, at most PROTO_MAX_PACKET).
 * Returns the packet length, or 0 when n > PROTO_MAX_DATA. */
uint8_t proto_encode(uint8_t *out, uint8_t id, uint8_t cmd, const uint8_t *data, uint8_t n);

/* ------------------------------------------------------------------ layer 2: RX queue */

/* A queue entry is a received byte (0x00..0xFF) or a line-fault marker, so that faults
 * reach layer 3 in order with the bytes around them. */
#define PROTO_Q_FAULT 0x8000u
#define PROTO_Q_FAULT_ENTRY(code) ((uint16_t)(PROTO_Q_FAULT | (uint8_t)(int8_t)(code)))

/* 1 when n entries can make a queue: a power of two (the indices wrap with a mask) from 2 to
 * 256 (8-bit indices: a byte store is atomic, and no node needs more). Each node sizes its own
 * queues (protocol/catalog.toml [nodes.<node>] rx_queue_size, the generated
 * PROTO_<NODE>_RX_QUEUE_SIZE) and checks them: typedef char x[PROTO_QUEUE_SIZE_OK(n) ? 1 : -1]; */
#define PROTO_QUEUE_SIZE_OK(n) ((n) >= 2u && (n) <= 256u && ((n) & ((n) - 1u)) == 0u)

/* The circular queue between a UART ISR (producer) and the main loop (consumer) over
 * storage the node provides. One slot stays free, so it holds size - 1 entries. An entry
 * that finds it full is lost; the queue remembers where (the first loss only, until it is
 * reported) and proto_queue_get reports it there, in order, as one rx_queue_overflow fault
 * entry. */
typedef struct {
    volatile uint16_t *entry; /* size entries */
    uint8_t mask;             /* size - 1 */
    volatile uint8_t head;    /* next write; written only by the producer (ISR) */
    volatile uint8_t tail;    /* next read; written only by the consumer (main loop) */
    volatile uint8_t lost_at; /* where the first lost entry would have gone: written by the
                                 producer only while lost is 0 */
    volatile uint8_t lost;    /* set by the producer on a loss, cleared by the consumer once
                                 it has reported it */
} proto_queue_t;

/* Empty the queue over storage[size] (at initialisation, before the ISR is enabled); size
 * must pass PROTO_QUEUE_SIZE_OK. */
void proto_queue_init(proto_queue_t *q, volatile uint16_t *storage, uint16_t size);
/* Producer side: 1 when a put now would find the queue full (a producer that can hold its
 * source off, like an I2C slave holding the clock, waits instead of losing the entry). The
 * producer side is inline: the RX interrupts call no function of it. */
static inline uint8_t proto_queue_full(const proto_queue_t *q)
{
    return (uint8_t)((uint8_t)((q->head + 1u) & q->mask) == q->tail);
}
/* Producer side. Returns 1 if stored, 0 if the queue was full (the entry is lost, and the
 * loss will be reported by proto_queue_get: the first loss only, until it is reported). */
static inline uint8_t proto_queue_put(proto_queue_t *q, uint16_t entry)
{
    uint8_t head = q->head;
    uint8_t next = (uint8_t)((head + 1u) & q->mask);

    if (next == q->tail) {
        if (!q->lost) {
            q->lost_at = head;
            q->lost = 1;
        }
        return 0;
    }
    q->entry[head] = entry;
    /* The entry must be in place before the consumer can see the new head. */
    q->head = next;
    return 1;
}
/* Consumer side. Returns 1 and the oldest entry, or 0 when empty. Where entries were lost it
 * returns PROTO_Q_FAULT_ENTRY(ST_RX_QUEUE_OVERFLOW) once: after every entry queued before the
 * loss, before those queued once the consumer had made room again. */
uint8_t proto_queue_get(proto_queue_t *q, uint16_t *entry);

/* ------------------------------------------------------------------ layer 3: receiver */

enum proto_rx_state {
    PROTO_RX_IDLE = 0,
    PROTO_RX_ID,
    PROTO_RX_CMD,
    PROTO_RX_LEN,
    PROTO_RX_DATA,
    PROTO_RX_CHECKSUM
};

/* Results of the feed functions: 0 nothing yet, 1 a verified packet, < 0 a status code. */
#define PROTO_RX_NONE 0
#define PROTO_RX_PACKET 1

/* The receiver frames every packet whole (CmdLen up to max_rx_buff, the checksum over all of
 * it) whatever the size of its data storage, which the node chooses: data[] keeps the first
 * `cap` data bytes and `n` counts them all, so a packet longer than the storage is still
 * framed and checked exactly like any other, and layer 4 refuses it (buffer_overflow, -8,
 * proto_dispatch). A receiver of every packet gives it PROTO_MAX_DATA bytes. */
typedef struct {
    uint8_t state;  /* enum proto_rx_state */
    uint8_t id;     /* of the packet being received / just completed */
    uint8_t cmd;
    uint8_t len;    /* CmdLen */
    uint8_t n;      /* data bytes received so far; the data length once complete */
    uint8_t sum;    /* running checksum */
    uint8_t ticks;  /* 1 ms ticks since the last byte while a packet is open */
    uint8_t cap;    /* bytes of data[] (at most PROTO_MAX_DATA) */
    uint8_t *data;  /* the first min(n, cap) data bytes */
} proto_rx_t;

/* Give the receiver its data storage (once, before the first byte) and reset it to IDLE; cap
 * is clamped to PROTO_MAX_DATA. */
void proto_rx_setup(proto_rx_t *rx, uint8_t *data, uint8_t cap);
/* Reset to IDLE (the storage stays). */
void proto_rx_init(proto_rx_t *rx);
/* 1 when every data byte of the packet just completed is in data[] (n <= cap). */
uint8_t proto_rx_whole(const proto_rx_t *rx);
/* Feed one byte. On PROTO_RX_PACKET, id/cmd/n/data describe the packet until the next feed. */
int8_t proto_rx_byte(proto_rx_t *rx, uint8_t b);
/* Feed one 1 ms tick: PROTO_RX_NONE, or ST_TIMEOUT when an open packet times out. */
int8_t proto_rx_tick(proto_rx_t *rx);
/* Feed a line fault (ST_FRAMING, ST_OVERRUN, ST_RX_QUEUE_OVERFLOW): aborts an open packet and
 * returns the code. */
int8_t proto_rx_fault(proto_rx_t *rx, int8_t code);
/* 1 while a packet is open (state != IDLE). */
uint8_t proto_rx_open(const proto_rx_t *rx);
/* 1 if the completed packet is addressed to my_id or broadcast. */
uint8_t proto_rx_for_node(const proto_rx_t *rx, uint8_t my_id);

/* ------------------------------------------------------------------ layer 4: dispatch */

typedef void (*proto_handler_t)(const proto_rx_t *pkt);

typedef struct {
    uint8_t cmd;          /* command letter */
    int8_t req_len;       /* data length, or PROTO_LEN_ANY */
    proto_handler_t run;  /* NULL: validate only (the host decoder's node mode) */
} proto_command_t;

/* Look the packet up in table[count]: ST_UNKNOWN_COMMAND, ST_PARSE_INCOMPLETE (a data length
 * not the command's), ST_BUFFER_OVERFLOW (more data than the receiver's storage keeps: a
 * command of any length, longer than this node takes), or run it and return ST_OK. */
int8_t proto_dispatch(const proto_command_t *table, uint8_t count, const proto_rx_t *pkt);

/* ------------------------------------------------------------------ latched status */

typedef struct {
    volatile int16_t code; /* most recent error, 0 when none since the last read */
} proto_status_t;

/* Latch an error (code < 0); 0 and positive values are ignored. */
void proto_status_set(proto_status_t *st, int16_t code);
/* Read and clear (the 'e' command). */
int16_t proto_status_take(proto_status_t *st);

/* ------------------------------------------------------------------ a node's port */

/* Layers 2-4 of one UART of a node, glued together. The UART RX ISR calls
 * proto_port_isr_byte / proto_port_isr_fault; the 1 ms tick ISR calls proto_port_isr_tick;
 * the main loop calls proto_port_poll, which drains the queue in order and then applies the
 * ticks counted since the last poll (the main loop runs after every interrupt, so a tick is
 * never applied late relative to a byte).
 *
 * Ticks are two free-running counters, each written by one side only, because a shared
 * "pending" counter would need a read-modify-write by the main loop that the tick ISR can
 * interrupt (a lost tick). Their difference is the number of ticks not yet applied. */
/* What a port does with its packets: its node's command table and where its errors are
 * latched. Constant on the chips (program memory, through the PSV window: no RAM). */
typedef struct {
    const proto_command_t *table;
    uint8_t count;
    int16_t status_offset;          /* 0, or PROTO_SUPERVISOR_UART2_OFFSET */
    proto_status_t *status;
} proto_port_config_t;

typedef struct {
    proto_queue_t q;
    proto_rx_t rx;
    const proto_port_config_t *cfg;
    volatile uint8_t ticks_counted; /* written only by the tick ISR */
    uint8_t ticks_applied;          /* written only by the main loop */
    uint8_t id;                     /* this node's ID on this port */
} proto_port_t;

/* Set up a port: id, what it does with its packets (cfg, which must outlive it),
 * queue[queue_size] the storage of its layer-2 queue (PROTO_QUEUE_SIZE_OK), data[data_size]
 * that of its receiver (at least the longest fixed-length request of the table). */
void proto_port_init(proto_port_t *p, uint8_t id, const proto_port_config_t *cfg,
                     volatile uint16_t *queue, uint16_t queue_size, uint8_t *data,
                     uint8_t data_size);
/* The ISR side is inline: an ISR that calls no function of its own keeps one frame less on
 * the stack (docs/xc16.md "Resource budgets"). */
/* RX ISR: queue a received byte; on a full queue the byte is lost, which proto_port_poll
 * reports as ST_RX_QUEUE_OVERFLOW after the entries queued before it (proto_queue.c). */
static inline void proto_port_isr_byte(proto_port_t *p, uint8_t b)
{
    (void)proto_queue_put(&p->q, b);
}
/* RX ISR: queue a line fault (ST_FRAMING or ST_OVERRUN); on a full queue it is lost like a
 * byte. */
static inline void proto_port_isr_fault(proto_port_t *p, int8_t code)
{
    (void)proto_queue_put(&p->q, PROTO_Q_FAULT_ENTRY(code));
}
/* Tick ISR: count one 1 ms tick. Free-running: wraps after 256 ticks, far beyond any
 * main-loop latency that leaves the queue intact. */
static inline void proto_port_isr_tick(proto_port_t *p)
{
    p->ticks_counted++;
}
/* Main loop: run layers 3 and 4 on everything queued, a queue overflow where it happened
 * (after the entries queued before the loss, before those queued after it, which keep
 * arriving while the loop drains the queue), then apply the pending ticks; every error is
 * latched in *status as code + status_offset. */
static inline void proto_port_poll(proto_port_t *p);
/* The same with back-pressure: between two packets (layer 3 idle) the port goes on only while
 * ready() says the node can take another one (e.g. its transmit ring has room for the
 * longest reply); otherwise the entries stay queued for the next poll. NULL: always ready. */
void proto_port_poll_ready(proto_port_t *p, uint8_t (*ready)(void));
static inline void proto_port_poll(proto_port_t *p)
{
    proto_port_poll_ready(p, 0);
}

#endif /* PROTO_H */
