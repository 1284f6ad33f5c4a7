/*
 * The control link: binary framed messages on stdin (requests) and stdout (outputs),
 * version VMCU_LINK_VERSION. Frame = type (1 byte), payload length (2 bytes, little-endian),
 * payload; integers little-endian, times in nanoseconds. docs/vmcu.md lists every message.
 */
#ifndef VMCU_LINK_H
#define VMCU_LINK_H

#include "vmcu.h"

#define VMCU_LINK_VERSION 1

enum {
    /* harness -> sim */
    LINK_RUN_UNTIL = 0x01,
    LINK_SET_PIN = 0x02,
    LINK_PULSE = 0x03,
    LINK_PERIODIC = 0x04,
    LINK_ENCODER = 0x05,
    LINK_ANALOG = 0x06,
    LINK_UART_RX = 0x07,
    LINK_HOLD_IRQ = 0x08,
    LINK_READ_VAR = 0x09,
    LINK_READ_SFR = 0x0A,
    LINK_QUIT = 0x0B,
    LINK_HOLD_MAIN = 0x0C,
    /* sim -> harness */
    LINK_HELLO = 0x81,
    LINK_SYNC = 0x82,
    LINK_UART_TX = 0x83,
    LINK_PIN = 0x84,
    LINK_PWM = 0x85,
    LINK_TRAP = 0x86,
    LINK_HANG = 0x87,
    LINK_VAR = 0x88,
    LINK_SFR = 0x89,
    LINK_ERROR = 0x8A,
    LINK_BYE = 0x8B
};

enum {
    LINK_ERR_NAME = 1,     /* unknown pin, vector, variable, register or analog input */
    LINK_ERR_PAST = 2,     /* a time before the current virtual time */
    LINK_ERR_MALFORMED = 3,
    LINK_ERR_FULL = 4      /* an input queue is full */
};

/* Take over stdin/stdout and send HELLO; `firmware` names the program. */
void vmcu_link_start(const char *firmware);

/* ---- the message codec (requests.c), shared by every driver */

/* A little-endian unsigned integer of n bytes. */
static inline uint64_t vmcu_le(const uint8_t *p, unsigned n)
{
    uint64_t v = 0;
    for (unsigned i = 0; i < n; i++)
        v |= (uint64_t)p[i] << (8 * i);
    return v;
}
/* Apply one request other than RUN_UNTIL and QUIT (timed inputs, READ_VAR, READ_SFR). */
void vmcu_link_request(uint8_t type, const uint8_t *payload, size_t len);
/* Encode the event log as output frames (UART_TX, PIN, PWM, TRAP, HANG) and empty it. */
void vmcu_link_encode_events(void);
/* Append an ERROR frame: code, then "what: name" (name may be NULL). */
void vmcu_link_error(uint8_t code, const char *what, const char *name);
/* Append a frame with this payload. */
void vmcu_link_put_frame(uint8_t type, const uint8_t *payload, size_t len);
/* The output frames so far, and emptying them. */
const uint8_t *vmcu_link_output(size_t *len);
void vmcu_link_output_clear(void);

#endif /* VMCU_LINK_H */
