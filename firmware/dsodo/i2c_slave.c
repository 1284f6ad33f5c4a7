#include "i2c_slave.h"

#include "commands.h"
#include "tx_ring.h"

proto_port_t i2c_port;

/* The port's layer-2 queue and its receiver's data: the catalogue's sizes for the supervisor
 * (protocol/catalog.toml [nodes.supervisor]). */
static volatile uint16_t rx_entries[PROTO_SUPERVISOR_RX_QUEUE_SIZE];
static uint8_t rx_data[PROTO_SUPERVISOR_RX_DATA_SIZE];
typedef char rx_queue_size_ok[PROTO_QUEUE_SIZE_OK(PROTO_SUPERVISOR_RX_QUEUE_SIZE) ? 1 : -1];
uint16_t i2c_overflows;

static tx_ring_t tx;

static uint8_t i2c_send(const uint8_t *data, uint8_t n)
{
    return tx_ring_put(&tx, data, n);
}

void i2c_slave_init(void)
{
    tx_ring_init(&tx);
    i2c_overflows = 0;
    proto_port_init(&i2c_port, PROTO_SUPERVISOR_ID, supervisor_commands,
                    SUPERVISOR_COMMAND_COUNT, PROTO_SUPERVISOR_I2C_OFFSET, &odo_status, rx_entries,
                    PROTO_SUPERVISOR_RX_QUEUE_SIZE, rx_data, sizeof rx_data);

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
         * bytes. An overflow means a byte came before the previous one was read. */
        if (I2CSTATbits.I2COV) {
            I2CSTATbits.I2COV = 0;
            i2c_overflows++;
            proto_port_isr_fault(&i2c_port, ST_OVERRUN);
        }
        b = (uint8_t)I2CRCV;
        if (I2CSTATbits.D_A) {
            proto_port_isr_byte(&i2c_port, b);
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
    commands_set_sink(i2c_send);
    proto_port_poll(&i2c_port);
}

void i2c_slave_isr_tick(void)
{
    proto_port_isr_tick(&i2c_port);
}
