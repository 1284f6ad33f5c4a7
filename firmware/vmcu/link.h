/*
 * The control link's messages, version VMCU_LINK_VERSION: what a harness asks of one MCU and
 * what the MCU reports. Frame = type (1 byte), payload length (2 bytes, little-endian),
 * payload; integers little-endian, times in nanoseconds. docs/vmcu.md lists every message.
 * The bench engine carries them per node inside its own link (docs/engine.md); requests.c
 * decodes and applies them.
 */
#ifndef VMCU_LINK_H
#define VMCU_LINK_H

#include "vmcu.h"

#define VMCU_LINK_VERSION 1

enum {
    /* harness -> MCU (0x01 RUN_UNTIL and 0x0B QUIT were the stand-alone process's: the
     * engine runs time now, with its own RUN and QUIT) */
    LINK_SET_PIN = 0x02,
    LINK_PULSE = 0x03,
    LINK_PERIODIC = 0x04,
    LINK_ENCODER = 0x05,
    LINK_ANALOG = 0x06,
    LINK_UART_RX = 0x07,
    LINK_HOLD_IRQ = 0x08,
    LINK_READ_VAR = 0x09,
    LINK_READ_SFR = 0x0A,
    LINK_HOLD_MAIN = 0x0C,
    LINK_I2C = 0x0D,       /* the harness as I2C bus master: a write and/or read */
    LINK_TIMING = 0x0E,    /* zero-time or timed mode, the cost table, the jitter seed */
    LINK_RESET = 0x0F,     /* a reset from outside at a time: power-on, brown-out, MCLR */
    LINK_READ_STATS = 0x10, /* the counters of vmcu_stats_t -> STATS */
    /* MCU -> harness (0x81 HELLO, 0x82 SYNC and 0x8B BYE: the engine's own now) */
    LINK_UART_TX = 0x83,
    LINK_PIN = 0x84,
    LINK_PWM = 0x85,
    LINK_TRAP = 0x86,
    LINK_HANG = 0x87,
    LINK_VAR = 0x88,
    LINK_SFR = 0x89,
    LINK_ERROR = 0x8A,
    LINK_I2C_EVENT = 0x8C, /* a byte the master read, or its STOP (VMCU_EV_I2C) */
    LINK_OC = 0x8D,        /* an output-compare PWM waveform changed (VMCU_EV_OC) */
    LINK_RESET_EVENT = 0x8E, /* the device reset (VMCU_EV_RESET): cause, RCON, why */
    LINK_STATS = 0x8F,     /* now and the counters (READ_STATS's answer) */
    LINK_TORN = 0x90       /* a torn access (VMCU_EV_TORN): kind, both sites and the values */
};

enum {
    LINK_ERR_NAME = 1,     /* unknown pin, vector, variable, register or analog input */
    LINK_ERR_PAST = 2,     /* a time before the current virtual time */
    LINK_ERR_MALFORMED = 3,
    LINK_ERR_FULL = 4      /* an input queue is full */
};

/* ---- the message codec (requests.c), shared by every driver */

/* A little-endian unsigned integer of n bytes. */
static inline uint64_t vmcu_le(const uint8_t *p, unsigned n)
{
    uint64_t v = 0;
    for (unsigned i = 0; i < n; i++)
        v |= (uint64_t)p[i] << (8 * i);
    return v;
}
/* Apply one request (a timed input, READ_VAR, READ_SFR). */
void vmcu_link_request(uint8_t type, const uint8_t *payload, size_t len);
/* Encode the event log as output frames (UART_TX, PIN, PWM, TRAP, HANG, I2C_EVENT, OC) and
 * empty it. */
void vmcu_link_encode_events(void);
/* Append an ERROR frame: code, then "what: name" (name may be NULL). */
void vmcu_link_error(uint8_t code, const char *what, const char *name);
/* Append a frame with this payload. */
void vmcu_link_put_frame(uint8_t type, const uint8_t *payload, size_t len);
/* The output frames so far, and emptying them. */
const uint8_t *vmcu_link_output(size_t *len);
void vmcu_link_output_clear(void);

#endif /* VMCU_LINK_H */
