#include "i2c_slave.h"

#include "commands.h"
#include "tx_ring.h"

proto_port_t i2c_port;

/* The port's layer-2 queue (I2C_RX_QUEUE_SIZE: the slave holds the clock when it is full) and
 * its receiver's data, the catalogue's for the supervisor (docs/dsodo.md "Memory budget"). */
static volatile uint16_t rx_entries[I2C_RX_QUEUE_SIZE];
static uint8_t rx_data[PROTO_SUPERVISOR_RX_DATA_SIZE];
typedef char rx_queue_size_ok[PROTO_QUEUE_SIZE_OK(I2C_RX_QUEUE_SIZE) ? 1 : -1];
static volatile uint8_t held;    /* a received byte left in I2CRCV, the clock held: no room */
static const proto_port_config_t port_config = {supervisor_commands, SUPERVISOR_COMMAND_COUNT,
                                                 PROTO_SUPERVISOR_I2C_OFFSET, &odo_status};

static tx_ring_t tx;
static uint8_t tx_buf[I2C_TX_SIZE];

/* The sink of this port's replies: the packet straight into the ring the master reads. It
 * holds one longest reply: a reply that finds the previous one still unread does not fit and
 * is dropped whole; the master reads each reply before its next request. */
static uint8_t i2c_reply(uint8_t cmd, const uint8_t *data, uint8_t n)
{
    return tx_ring_put_packet(&tx, PROTO_SUPERVISOR_ID, cmd, data, n);
}

void i2c_slave_init(void)
{
    tx_ring_init(&tx, tx_buf, sizeof tx_buf);
    held = 0;
    proto_port_init(&i2c_port, PROTO_SUPERVISOR_ID, &port_config, rx_entries,
                    sizeof rx_entries / sizeof rx_entries[0], rx_data, sizeof rx_data);

    I2CCON = 0;
    I2CADD = PROTO_SUPERVISOR_I2C_ADDRESS;
    I2CCONbits.STREN = 1;        /* hold the clock after each received byte until it is read */
    IFS0bits.SI2CIF = 0;
    IPC3bits.SI2CIP = IPL_I2C;
    IEC0bits.SI2CIE = 1;
    I2CCONbits.I2CEN = 1;
}

/* One interrupt per address match and per byte, either way (FRM, I2C slave). */
ISR(_SI2CInterrupt)
{
    uint8_t b;

    IFS0bits.SI2CIF = 0;
    if (!I2CSTATbits.R_W) {
        /* The main board writes: the address byte opens a transfer, data bytes are packet
         * bytes. An overflow means a byte came before the previous one was read (the clock
         * is held after every byte: only a master that ignores the stretch can cause it). */
        if (I2CSTATbits.I2COV) {
            I2CSTATbits.I2COV = 0;
            proto_port_isr_fault(&i2c_port, ST_OVERRUN);
        }
        if (!I2CSTATbits.D_A) {
            (void)I2CRCV;        /* our address */
        } else if (proto_queue_full(&i2c_port.q)) {
            held = 1;            /* the byte waits in I2CRCV, the clock low (STREN): the
                                    master waits until the main loop has made room */
            return;
        } else {
            proto_port_isr_byte(&i2c_port, (uint8_t)I2CRCV);
        }
        I2CCONbits.SCLREL = 1;
        return;
    }
    /* The main board reads: after the address, and after each byte it acknowledged, the clock
     * is held until the next byte is in I2CTRN. A NACK ends the read. */
    if (!I2CSTATbits.D_A) {
        (void)I2CRCV;
    } else if (I2CSTATbits.ACKSTAT) {
        return;
    }
    I2CTRN = tx_ring_get(&tx, &b) ? b : I2C_IDLE_BYTE;
    I2CCONbits.SCLREL = 1;
}

void i2c_slave_poll(void)
{
    commands_set_sink(i2c_reply);
    proto_port_poll(&i2c_port);
    if (held) {
        /* the queue has room again; the master cannot clock anything while it waits, so the
         * ISR does not run meanwhile and this is the only producer */
        held = 0;
        proto_port_isr_byte(&i2c_port, (uint8_t)I2CRCV);
        I2CCONbits.SCLREL = 1;
    }
}

void i2c_slave_isr_tick(void)
{
    proto_port_isr_tick(&i2c_port);
}
