/*
 * libFuzzer harness: one node's UART port through its real entry points (proto_port_isr_byte,
 * _isr_fault, _isr_tick from the "ISR", proto_port_poll from the "main loop"), with the main
 * loop starved on demand so the layer-2 queue (the node's rx_queue_size) overflows, and the
 * node's receiver keeping its rx_data_size of a packet. A small model of layer 2
 * (docs/protocol.md: entries in order, a full queue loses the entry and reports -11 after the
 * queued ones, ticks applied after the queue) turns the input into the sequence layer 3 must
 * see; rx_model.c judges that sequence. Properties: after every poll the latched status is
 * the most recent error (plus the port's status offset) since the last 'e'; 'e' returns it.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_check.h"
#include "fuzz_input.h"
#include "proto.h"
#include "rx_model.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The port counts ticks in a uint8_t between polls (proto.h): a main loop that misses 256
 * ticks is outside its design, so the harness never starves it that long. */
#define MAX_TICKS_BETWEEN_POLLS 200u

static fuzz_tok_t tokens[FUZZ_MAX_TOKENS];
static fuzz_tok_t seen[FUZZ_MAX_TOKENS + FUZZ_MAX_TOKENS / 2u]; /* what layer 3 must see */
static fuzz_event_t events[FUZZ_MAX_TOKENS + FUZZ_MAX_TOKENS / 2u];

typedef struct {
    size_t seen_len; /* tokens of `seen` handed to layer 3 by the end of this poll */
    int16_t status;  /* the latched status after it */
} poll_record_t;

static poll_record_t polls[FUZZ_MAX_TOKENS + 1u];
static size_t npolls;
static int16_t taken[FUZZ_MAX_TOKENS];
static size_t ntaken;

static proto_status_t status;
static proto_port_t port;
static proto_port_config_t port_config;
static volatile uint16_t port_queue[PROTO_MC_RX_QUEUE_SIZE > PROTO_SUPERVISOR_RX_QUEUE_SIZE
                                        ? PROTO_MC_RX_QUEUE_SIZE
                                        : PROTO_SUPERVISOR_RX_QUEUE_SIZE];
static uint8_t port_data[PROTO_MAX_DATA];

/* The read-status command of both nodes: the property checks what it returned. */
static void on_read_status(const proto_rx_t *pkt)
{
    (void)pkt;
    taken[ntaken++] = proto_status_take(&status);
}

#define PORT_ROW(name, letter, req_len, reply_len) \
    {(letter), (req_len), (letter) == MC_READ_STATUS_CMD ? on_read_status : NULL},
static const proto_command_t mc_table[] = {MC_COMMANDS(PORT_ROW)};
#undef PORT_ROW
#define PORT_ROW(name, letter, req_len, reply_len) \
    {(letter), (req_len), (letter) == SUPERVISOR_READ_STATUS_CMD ? on_read_status : NULL},
static const proto_command_t supervisor_table[] = {SUPERVISOR_COMMANDS(PORT_ROW)};

typedef struct {
    size_t pending;  /* entries in the layer-2 queue, in the model */
    size_t pending_from;
    uint8_t lost;
    unsigned ticks;
    size_t nseen;
    size_t next;     /* next token to move into `seen` */
} layer2_model_t;

static void seen_put(layer2_model_t *m, uint8_t kind, uint8_t value, int8_t code)
{
    seen[m->nseen].kind = kind;
    seen[m->nseen].value = value;
    seen[m->nseen].code = code;
    m->nseen++;
}

/* The main loop's poll, in the firmware and in the model. */
static void poll_both(layer2_model_t *m, const uint8_t *queued_mark, size_t upto)
{
    size_t k;
    for (k = m->pending_from; k < upto; k++) {
        if (queued_mark[k]) {
            seen_put(m, tokens[k].kind, tokens[k].value, tokens[k].code);
        }
    }
    m->pending_from = upto;
    m->pending = 0;
    if (m->lost) {
        seen_put(m, FUZZ_TOK_FAULT, 0, ST_RX_QUEUE_OVERFLOW);
        m->lost = 0;
    }
    while (m->ticks > 0u) {
        seen_put(m, FUZZ_TOK_TICK, 0, 0);
        m->ticks--;
    }
    proto_port_poll(&port);
    polls[npolls].seen_len = m->nseen;
    polls[npolls].status = status.code;
    npolls++;
}

static uint8_t queued_mark[FUZZ_MAX_TOKENS];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_config_t cfg;
    layer2_model_t m;
    size_t n;
    size_t nev;
    size_t i;
    size_t e = 0;
    size_t take_i = 0;
    uint8_t starving = 0;
    uint8_t open_at_end;
    int16_t latched = 0;
    uint8_t status_cmd;
    uint16_t queue_size;

    if (size > FUZZ_MAX_INPUT) {
        return 0;
    }
    n = fuzz_tokens(data, size, &cfg, tokens, FUZZ_MAX_TOKENS);
    if (cfg.node == FUZZ_NODE_SNIFFER) {
        cfg.node = FUZZ_NODE_MC; /* a port always belongs to a node */
    }
    memset(&m, 0, sizeof m);
    npolls = 0;
    ntaken = 0;
    status.code = ST_OK;
    status_cmd = cfg.node == FUZZ_NODE_MC ? MC_READ_STATUS_CMD : SUPERVISOR_READ_STATUS_CMD;
    /* the node's own sizes: its queue (rx_queue_size) and what its receiver keeps */
    queue_size = fuzz_node_queue_size(cfg.node);
    if (cfg.node == FUZZ_NODE_MC) {
        port_config.table = mc_table;
        port_config.count = (uint8_t)(sizeof mc_table / sizeof mc_table[0]);
    } else {
        port_config.table = supervisor_table;
        port_config.count = (uint8_t)(sizeof supervisor_table / sizeof supervisor_table[0]);
    }
    port_config.status_offset = cfg.status_offset;
    port_config.status = &status;
    proto_port_init(&port, cfg.id, &port_config, port_queue, queue_size, port_data,
                    fuzz_node_data_size(cfg.node));

    for (i = 0; i < n; i++) {
        const fuzz_tok_t *t = &tokens[i];
        queued_mark[i] = 0;
        switch (t->kind) {
        case FUZZ_TOK_BYTE:
        case FUZZ_TOK_FAULT:
            if (m.pending < queue_size - 1u) {
                m.pending++;
                queued_mark[i] = 1;
            } else {
                m.lost = 1;
            }
            if (t->kind == FUZZ_TOK_BYTE) {
                proto_port_isr_byte(&port, t->value);
            } else {
                proto_port_isr_fault(&port, t->code);
            }
            break;
        case FUZZ_TOK_TICK:
            if (m.ticks >= MAX_TICKS_BETWEEN_POLLS) {
                continue; /* not delivered to the firmware either */
            }
            m.ticks++;
            proto_port_isr_tick(&port);
            break;
        case FUZZ_TOK_STARVE:
            starving = 1;
            continue;
        default:
            starving = 0;
            break;
        }
        if (!starving) {
            poll_both(&m, queued_mark, i + 1u);
        }
    }
    poll_both(&m, queued_mark, n); /* the main loop runs again in the end */

    nev = rx_model_run(&cfg, seen, m.nseen, events, sizeof events / sizeof events[0],
                       &open_at_end);
    FUZZ_CHECK(open_at_end == proto_rx_open(&port.rx), "model and port disagree on open");
    for (i = 0; i < npolls; i++) {
        for (; e < nev && events[e].decided < polls[i].seen_len; e++) {
            const fuzz_event_t *ev = &events[e];
            if (ev->kind == FUZZ_EV_ERROR) {
                FUZZ_CHECK(fuzz_code_known(ev->code), "model code not in the catalogue");
                latched = (int16_t)(ev->code + cfg.status_offset);
            } else if (ev->cmd == status_cmd) {
                FUZZ_CHECK(take_i < ntaken, "'e' accepted by the model did not run");
                FUZZ_CHECK(taken[take_i] == latched, "'e' returned another status");
                take_i++;
                latched = ST_OK;
            }
        }
        FUZZ_CHECK(polls[i].status == latched, "latched status is not the most recent error");
    }
    FUZZ_CHECK(take_i == ntaken, "'e' ran more often than the model accepted it");
    return 0;
}
