/*
 * UART2, telemetry with the remote PC (seed: "UART2 for telemetry"): the same layers as the
 * motor controllers' port (ISR -> queue -> receive state machine -> the supervisor's command
 * table), errors latched as code - 100, replies and the continuous stream sent from a ring by
 * the TX interrupt.
 */
#ifndef TELEMETRY_H
#define TELEMETRY_H

#include <stdint.h>

#include "board.h"
#include "commands.h"
#include "proto.h"

#define TELEMETRY_BRG ((uint16_t)((FCY_HZ + 8UL * PROTO_BAUD) / (16UL * PROTO_BAUD) - 1UL))
/* The transmit ring holds the longest reply and a continuous-telemetry record at once (one
 * slot stays free; docs/dsodo.md "Memory budget"): 8.7 ms of line at 57600 baud. So a record
 * going out never holds a request back, and a request waits (in the receive queue) only
 * behind a long reply. */
#define TELEMETRY_TX_SIZE (SUPERVISOR_REPLY_PACKET_MAX + STREAM_PACKET_MAX + 1u)

extern proto_port_t telemetry_port;

void telemetry_init(void);
/* Main loop: run what came in (a request waits while the ring has no room for its reply). */
void telemetry_poll(void);
/* Main loop, once per 1 ms tick: the continuous stream every TELEMETRY_PERIOD_MS (a record
 * waits for room in the ring). */
void telemetry_tick(uint32_t now_ms);
/* The 1 ms tick (TMR1 ISR): the receive timeout. */
void telemetry_isr_tick(void);
ISR(_U2RXInterrupt);
ISR(_U2TXInterrupt);

#endif /* TELEMETRY_H */
