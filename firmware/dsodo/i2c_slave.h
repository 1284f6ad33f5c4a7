/*
 * The I2C slave to the main board (seed: "The physical-layer-independent protocol is used with
 * the I2C bus, as well as to communicate with the main board"; docs/dsodo.md "I2C"): the main
 * board writes a request packet to PROTO_SUPERVISOR_I2C_ADDRESS, then reads the reply from the
 * same address; the bytes go through the same layers and the same command table as telemetry,
 * errors latched as code + PROTO_SUPERVISOR_I2C_OFFSET. A read with no reply pending returns
 * 0x00 bytes, which can never be a packet's '@', so the master reads 4 bytes and, on '@', the
 * CmdLen bytes that follow.
 */
#ifndef I2C_SLAVE_H
#define I2C_SLAVE_H

#include <stdint.h>

#include "board.h"
#include "commands.h"
#include "proto.h"

#define I2C_IDLE_BYTE 0x00u
/* Sizes (docs/dsodo.md "Memory budget"). The receive queue: a power of two. When it is full
 * the slave holds the clock (the byte stays in I2CRCV) until the main loop has made room, so
 * it never loses a byte and needs no more than a few entries. The transmit ring holds the
 * longest reply (one slot stays free): the master reads one reply per request. */
#define I2C_RX_QUEUE_SIZE 4u
#define I2C_TX_SIZE (SUPERVISOR_REPLY_PACKET_MAX + 1u)

extern proto_port_t i2c_port;

void i2c_slave_init(void);
/* Main loop: run what the main board wrote, then release the clock if a byte waited for
 * room. */
void i2c_slave_poll(void);
/* The 1 ms tick (TMR1 ISR): the receive timeout. */
void i2c_slave_isr_tick(void);
ISR(_SI2CInterrupt);

#endif /* I2C_SLAVE_H */
