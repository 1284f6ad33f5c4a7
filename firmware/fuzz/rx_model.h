/*
 * A second model of layers 3 and 4 (docs/protocol.md), written differently from the
 * firmware's byte-at-a-time state machine so that the two can judge each other: at each idle
 * position it looks ahead over the tokens for the whole packet, then decides it at once
 * (checksum summed over the collected bytes, layer 4 by a 256-entry table).
 */
#ifndef RX_MODEL_H
#define RX_MODEL_H

#include <stddef.h>
#include <stdint.h>

#include "fuzz_input.h"
#include "proto.h"

enum { FUZZ_EV_PACKET = 1, FUZZ_EV_ERROR = 2 };

typedef struct {
    uint8_t kind;     /* FUZZ_EV_PACKET or FUZZ_EV_ERROR */
    int8_t code;      /* ERROR: the status code */
    uint32_t offset;  /* as docs/protocol.md, "Event offsets" */
    uint32_t decided; /* index of the token that decided the event */
    uint8_t id;
    uint8_t cmd;
    uint8_t n;
    uint8_t data[PROTO_MAX_DATA];
} fuzz_event_t;

/* Run the model over tokens[n] (BYTE, TICK and FAULT; the others are ignored). Returns the
 * number of events written to ev (at most max). *open_at_end is 1 when a packet is still
 * open after the last token. */
size_t rx_model_run(const fuzz_config_t *cfg, const fuzz_tok_t *tok, size_t n,
                    fuzz_event_t *ev, size_t max, uint8_t *open_at_end);

/* The request data a node's receiver keeps (the catalogue's rx_data_size; PROTO_MAX_DATA for
 * the sniffer) and the entries of its layer-2 queues (rx_queue_size; the mc's for the
 * sniffer). */
uint8_t fuzz_node_data_size(uint8_t node);
uint16_t fuzz_node_queue_size(uint8_t node);

/* 1 if code is a status code of the catalogue. */
int fuzz_code_known(int code);

#endif /* RX_MODEL_H */
