/*
 * UART1 on the alternate pins (U1ATX/U1ARX), 57600 8N1, shared with the other motor
 * controller: the RX ISR feeds the protocol port; replies go through an interrupt-driven
 * software TX buffer; the transmitter (UTXEN) is on only while the supervisor holds INT1 high
 * and the controller has left start-up, otherwise the TX pin is an input (three-state).
 */
#ifndef UART1_H
#define UART1_H

#include <stdint.h>

#include "board.h"

/* U1BRG = Fcy / (16 baud) - 1, rounded: 31 exactly for 57600 baud at 29.4912 MHz. */
#define UART1_BRG ((uint16_t)((FCY_HZ + 8UL * PROTO_BAUD) / (16UL * PROTO_BAUD) - 1UL))
/* Room for three of the longest replies; a power of two so the indices wrap with a mask. From
 * the catalogue (protocol/catalog.toml), which the host's oracle reads too. */
#define UART1_TX_BUF_SIZE PROTO_MC_TX_BUFFER_SIZE

extern volatile uint16_t uart1_tx_dropped;  /* replies that did not fit (debug) */

/* UART on, receiver and RX interrupt on, transmitter off, TX pin three-stated; INT1 edges. */
void uart1_init(void);
/* Queue a packet whole, or drop it whole (counted) if the buffer lacks room. Returns 1 if
 * queued. It leaves as soon as INT1 allows. */
uint8_t uart1_send(const uint8_t *data, uint8_t n);
/* Start the TX interrupt if bytes wait and the transmitter is on. */
void uart1_tx_kick(void);
/* Leave start-up: from now on UTXEN follows INT1. */
void uart1_tx_allow(void);
/* Interrupt service routines of this module. */
ISR(_U1RXInterrupt);
ISR(_U1TXInterrupt);
ISR(_INT1Interrupt);


#endif /* UART1_H */
