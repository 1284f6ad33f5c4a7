/* The look-ahead model of rx_model.h. It keeps no state machine: a packet is judged only
 * when the tokens that complete or abort it have been found. */
#include "rx_model.h"

#include <string.h>

#define NO_COMMAND (-2)

#define MODEL_ROW(name, letter, req_len, reply_len) t[(uint8_t)(letter)] = (req_len);

/* Request length by command byte, per node; built once (the harness runs millions of
 * inputs a minute). */
static const int8_t *node_lengths(uint8_t node)
{
    static int8_t tables[3][256];
    static uint8_t built;
    int n;
    int i;

    if (!built) {
        for (n = 0; n < 3; n++) {
            int8_t *t = tables[n];
            for (i = 0; i < 256; i++) {
                t[i] = NO_COMMAND;
            }
            if (n == FUZZ_NODE_MC) {
                MC_COMMANDS(MODEL_ROW)
            } else if (n == FUZZ_NODE_SUPERVISOR) {
                SUPERVISOR_COMMANDS(MODEL_ROW)
            }
        }
        built = 1;
    }
    return tables[node < 3u ? node : 0u];
}

uint8_t fuzz_node_data_size(uint8_t node)
{
    if (node == FUZZ_NODE_MC) {
        return PROTO_MC_RX_DATA_SIZE;
    }
    if (node == FUZZ_NODE_SUPERVISOR) {
        return PROTO_SUPERVISOR_RX_DATA_SIZE;
    }
    return PROTO_MAX_DATA;
}

uint16_t fuzz_node_queue_size(uint8_t node)
{
    return node == FUZZ_NODE_SUPERVISOR ? PROTO_SUPERVISOR_RX_QUEUE_SIZE
                                        : PROTO_MC_RX_QUEUE_SIZE;
}

#define CODE_CASE(name, code, text) case (code):

int fuzz_code_known(int code)
{
    switch (code) {
    PROTO_STATUSES(CODE_CASE)
        return 1;
    default:
        return 0;
    }
}

typedef struct {
    fuzz_event_t *ev;
    size_t max;
    size_t count;
} sink_t;

static fuzz_event_t *emit(sink_t *s, uint8_t kind, int8_t code, uint32_t offset, size_t decided)
{
    fuzz_event_t *e;
    if (s->count >= s->max) {
        return NULL;
    }
    e = &s->ev[s->count++];
    /* data stays as it is: only n bytes of it are ever compared */
    e->id = 0;
    e->cmd = 0;
    e->n = 0;
    e->kind = kind;
    e->code = code;
    e->offset = offset;
    e->decided = (uint32_t)decided;
    return e;
}

/* Layer 4 (or the sniffer) for a verified packet. */
static void deliver(sink_t *s, const fuzz_config_t *cfg, const int8_t *len_of, uint32_t start,
                    size_t decided, const uint8_t *body, uint8_t nbody)
{
    uint8_t id = body[0];
    uint8_t cmd = body[1];
    uint8_t ndata = (uint8_t)(nbody - 4u); /* id cmd len ... checksum */
    fuzz_event_t *e;

    if (cfg->node != FUZZ_NODE_SNIFFER) {
        if (id != cfg->id && id != PROTO_BROADCAST_ID) {
            return;
        }
        if (len_of[cmd] == NO_COMMAND) {
            emit(s, FUZZ_EV_ERROR, ST_UNKNOWN_COMMAND, start, decided);
            return;
        }
        if (len_of[cmd] != PROTO_LEN_ANY && len_of[cmd] != (int8_t)ndata) {
            emit(s, FUZZ_EV_ERROR, ST_PARSE_INCOMPLETE, start, decided);
            return;
        }
        if (ndata > fuzz_node_data_size(cfg->node)) {
            emit(s, FUZZ_EV_ERROR, ST_BUFFER_OVERFLOW, start, decided); /* more than it keeps */
            return;
        }
    }
    e = emit(s, FUZZ_EV_PACKET, 0, start, decided);
    if (e != NULL) {
        e->id = id;
        e->cmd = cmd;
        e->n = ndata;
        memcpy(e->data, body + 3, ndata);
    }
}

size_t rx_model_run(const fuzz_config_t *cfg, const fuzz_tok_t *tok, size_t n,
                    fuzz_event_t *ev, size_t max, uint8_t *open_at_end)
{
    const int8_t *len_of = node_lengths(cfg->node);
    sink_t s = {ev, max, 0};
    uint32_t pos = 0; /* offset of the next byte the line delivers */
    size_t i = 0;

    *open_at_end = 0;
    while (i < n) {
        const fuzz_tok_t *t = &tok[i];
        uint8_t body[3 + PROTO_MAX_RX_BUFF]; /* id cmd len data... checksum */
        uint8_t nbody = 0;
        uint8_t want = 3;
        uint8_t silent = 0;
        uint32_t start;
        uint32_t p;
        size_t j;
        int done = 0;

        if (t->kind == FUZZ_TOK_FAULT) {
            emit(&s, FUZZ_EV_ERROR, t->code, pos, i);
            pos += (t->code == ST_FRAMING) ? 1u : 0u;
            i++;
            continue;
        }
        if (t->kind != FUZZ_TOK_BYTE) {
            i++; /* ticks in idle do nothing */
            continue;
        }
        if (t->value != PROTO_HEADER) {
            emit(&s, FUZZ_EV_ERROR, ST_OUT_OF_SEQUENCE, pos, i);
            pos++;
            i++;
            continue;
        }
        /* a packet opens: find what completes or aborts it */
        start = pos;
        p = pos + 1u;
        for (j = i + 1; j < n && !done; j++) {
            const fuzz_tok_t *u = &tok[j];
            if (u->kind == FUZZ_TOK_TICK) {
                if (++silent >= PROTO_RX_TIMEOUT_TICKS) {
                    emit(&s, FUZZ_EV_ERROR, ST_TIMEOUT, start, j);
                    done = 1;
                }
                continue;
            }
            if (u->kind == FUZZ_TOK_FAULT) {
                emit(&s, FUZZ_EV_ERROR, u->code, p, j);
                p += (u->code == ST_FRAMING) ? 1u : 0u;
                done = 1;
                continue;
            }
            if (u->kind != FUZZ_TOK_BYTE) {
                continue;
            }
            silent = 0;
            body[nbody++] = u->value;
            p++;
            if (nbody == 3u) {
                uint8_t len = body[2];
                if (len == 0u || len > PROTO_MAX_RX_BUFF) {
                    emit(&s, FUZZ_EV_ERROR, ST_BUFFER_OVERFLOW, p - 1u, j);
                    done = 1;
                    continue;
                }
                want = (uint8_t)(3u + len);
            }
            if (nbody == want) {
                unsigned sum = PROTO_HEADER;
                uint8_t k;
                for (k = 0; k + 1u < nbody; k++) {
                    sum += body[k];
                }
                if ((uint8_t)sum == body[nbody - 1u]) {
                    deliver(&s, cfg, len_of, start, j, body, nbody);
                } else {
                    emit(&s, FUZZ_EV_ERROR, ST_CHECKSUM, p - 1u, j);
                }
                done = 1;
            }
        }
        if (!done) {
            *open_at_end = 1;
            break;
        }
        pos = p;
        i = j;
    }
    return s.count;
}
