/*
 * libFuzzer harness: the firmware's layers 3-4 (proto_rx_*, proto_dispatch) against the
 * look-ahead model of rx_model.c, event by event, plus properties that hold whatever the
 * input: offsets never go back, every byte-driven event leaves the receiver idle, codes are
 * the catalogue's, a delivered packet re-encodes to the bytes that carried it.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_check.h"
#include "fuzz_input.h"
#include "proto.h"
#include "rx_model.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define TABLE_ROW(name, letter, req_len, reply_len) {(letter), (req_len), NULL},
static const proto_command_t mc_table[] = {MC_COMMANDS(TABLE_ROW)};
static const proto_command_t supervisor_table[] = {SUPERVISOR_COMMANDS(TABLE_ROW)};

static fuzz_tok_t tokens[FUZZ_MAX_TOKENS];
static fuzz_event_t want[FUZZ_MAX_TOKENS];
static fuzz_event_t got[FUZZ_MAX_TOKENS];

typedef struct {
    const fuzz_config_t *cfg;
    const proto_command_t *table;
    uint8_t count;
    proto_rx_t rx;
    uint8_t rx_data[PROTO_MAX_DATA]; /* rx keeps the node's rx_data_size of it */
    uint32_t pos;     /* offset of the next byte */
    uint32_t start;   /* offset of the open packet's '@' */
    size_t nevents;
} firmware_t;

static void record(firmware_t *fw, size_t tok, int8_t code, uint32_t offset)
{
    fuzz_event_t *e = &got[fw->nevents++];
    e->decided = (uint32_t)tok;
    e->code = 0;
    e->id = 0;
    e->cmd = 0;
    e->n = 0;
    if (code == PROTO_RX_PACKET) {
        e->kind = FUZZ_EV_PACKET;
        e->offset = fw->start;
        e->id = fw->rx.id;
        e->cmd = fw->rx.cmd;
        e->n = fw->rx.n;
        memcpy(e->data, fw->rx.data, fw->rx.n);
    } else {
        e->kind = FUZZ_EV_ERROR;
        e->code = code;
        e->offset = offset;
    }
}

/* A verified packet re-encoded with proto_encode must be the bytes the line carried. */
static void check_reencode(const proto_rx_t *rx)
{
    uint8_t out[PROTO_MAX_PACKET];
    uint8_t n = proto_encode(out, rx->id, rx->cmd, rx->data, rx->n);
    proto_rx_t again;
    uint8_t again_data[PROTO_MAX_DATA];
    int8_t r = PROTO_RX_NONE;
    uint8_t i;

    FUZZ_CHECK(n == (uint8_t)(rx->n + 5u), "proto_encode length is data + 5");
    proto_rx_setup(&again, again_data, sizeof again_data);
    for (i = 0; i < n; i++) {
        r = proto_rx_byte(&again, out[i]);
        FUZZ_CHECK(i + 1u == n || r == PROTO_RX_NONE, "re-encoded packet decides early");
    }
    FUZZ_CHECK(r == PROTO_RX_PACKET, "re-encoded packet is not accepted");
    FUZZ_CHECK(again.n == rx->n && memcmp(again.data, rx->data, rx->n) == 0,
               "re-encoded packet carries other data");
}

static void feed_byte(firmware_t *fw, size_t tok, uint8_t b)
{
    uint8_t was_open = proto_rx_open(&fw->rx);
    uint32_t offset = fw->pos++;
    int8_t r;

    if (!was_open) {
        fw->start = offset;
    }
    r = proto_rx_byte(&fw->rx, b);
    FUZZ_CHECK(fw->rx.state <= PROTO_RX_CHECKSUM, "receiver state out of range");
    FUZZ_CHECK(fw->rx.n <= PROTO_MAX_DATA, "receiver data count beyond its buffer");
    if (r == PROTO_RX_NONE) {
        FUZZ_CHECK(proto_rx_open(&fw->rx), "a byte was consumed silently while idle");
        return;
    }
    FUZZ_CHECK(!proto_rx_open(&fw->rx), "receiver still open after an event");
    if (r == PROTO_RX_PACKET) {
        FUZZ_CHECK(was_open, "a packet from a single byte");
        FUZZ_CHECK(fw->rx.n + 1u == fw->rx.len, "packet data count is not CmdLen - 1");
        if (proto_rx_whole(&fw->rx)) {
            check_reencode(&fw->rx); /* a node refuses the others at layer 4 (-8) */
        } else {
            FUZZ_CHECK(fw->table != NULL, "a sniffer keeps every packet whole");
        }
        if (fw->table != NULL) {
            if (!proto_rx_for_node(&fw->rx, fw->cfg->id)) {
                return;
            }
            r = proto_dispatch(fw->table, fw->count, &fw->rx);
            if (r == ST_OK) {
                r = PROTO_RX_PACKET;
            } else {
                offset = fw->start;
            }
        }
    }
    FUZZ_CHECK(r == PROTO_RX_PACKET || fuzz_code_known(r), "code not in the catalogue");
    record(fw, tok, r, offset);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_config_t cfg;
    firmware_t fw;
    size_t n;
    size_t nwant;
    size_t i;
    uint8_t open_at_end;
    uint32_t last_offset = 0;

    if (size > FUZZ_MAX_INPUT) {
        return 0;
    }
    n = fuzz_tokens(data, size, &cfg, tokens, FUZZ_MAX_TOKENS);
    memset(&fw, 0, sizeof fw);
    fw.cfg = &cfg;
    if (cfg.node == FUZZ_NODE_MC) {
        fw.table = mc_table;
        fw.count = (uint8_t)(sizeof mc_table / sizeof mc_table[0]);
    } else if (cfg.node == FUZZ_NODE_SUPERVISOR) {
        fw.table = supervisor_table;
        fw.count = (uint8_t)(sizeof supervisor_table / sizeof supervisor_table[0]);
    }
    proto_rx_setup(&fw.rx, fw.rx_data, fuzz_node_data_size(cfg.node));

    for (i = 0; i < n; i++) {
        const fuzz_tok_t *t = &tokens[i];
        int8_t r;
        switch (t->kind) {
        case FUZZ_TOK_BYTE:
            feed_byte(&fw, i, t->value);
            break;
        case FUZZ_TOK_TICK: {
            uint8_t was_open = proto_rx_open(&fw.rx);
            r = proto_rx_tick(&fw.rx);
            if (r != PROTO_RX_NONE) {
                FUZZ_CHECK(was_open && r == ST_TIMEOUT, "a tick decided something but timeout");
                FUZZ_CHECK(!proto_rx_open(&fw.rx), "open after a timeout");
                record(&fw, i, r, fw.start);
            }
            break;
        }
        case FUZZ_TOK_FAULT:
            r = proto_rx_fault(&fw.rx, t->code);
            FUZZ_CHECK(r == t->code, "a line fault reported as another code");
            FUZZ_CHECK(!proto_rx_open(&fw.rx), "open after a line fault");
            record(&fw, i, r, fw.pos);
            fw.pos += (t->code == ST_FRAMING) ? 1u : 0u;
            break;
        default:
            break; /* starvation means nothing below layer 2 */
        }
    }

    nwant = rx_model_run(&cfg, tokens, n, want, FUZZ_MAX_TOKENS, &open_at_end);
    FUZZ_CHECK(open_at_end == proto_rx_open(&fw.rx), "model and firmware disagree on open");
    FUZZ_CHECK(nwant == fw.nevents, "model and firmware give different event counts");
    for (i = 0; i < nwant; i++) {
        const fuzz_event_t *a = &want[i];
        const fuzz_event_t *b = &got[i];
        FUZZ_CHECK(a->kind == b->kind && a->code == b->code, "event kind or code differs");
        FUZZ_CHECK(a->offset == b->offset, "event offset differs");
        FUZZ_CHECK(a->decided == b->decided, "event decided by another token");
        FUZZ_CHECK(a->id == b->id && a->cmd == b->cmd && a->n == b->n &&
                       memcmp(a->data, b->data, a->n) == 0,
                   "packet fields differ");
        FUZZ_CHECK(b->offset >= last_offset, "event offsets went back");
        FUZZ_CHECK(b->offset < fw.pos || (b->kind == FUZZ_EV_ERROR && b->offset == fw.pos),
                   "event offset beyond the input");
        last_offset = b->offset;
    }
    return 0;
}
