#include "telemetry.h"

#include "commands.h"
#include "tx_ring.h"

proto_port_t telemetry_port;

/* The port's layer-2 queue and its receiver's data: the catalogue's sizes for the supervisor
 * (docs/dsodo.md "Memory budget"). */
static volatile uint16_t rx_entries[PROTO_SUPERVISOR_RX_QUEUE_SIZE];
static uint8_t rx_data[PROTO_SUPERVISOR_RX_DATA_SIZE];
typedef char rx_queue_size_ok[PROTO_QUEUE_SIZE_OK(PROTO_SUPERVISOR_RX_QUEUE_SIZE) ? 1 : -1];
static const proto_port_config_t port_config = {supervisor_commands, SUPERVISOR_COMMAND_COUNT,
                                                 PROTO_SUPERVISOR_UART2_OFFSET, &odo_status};

static tx_ring_t tx;
static uint8_t tx_buf[TELEMETRY_TX_SIZE];
static uint8_t stream_due;       /* a stream record waits for room in the ring */

void telemetry_init(void)
{
    tx_ring_init(&tx, tx_buf, sizeof tx_buf);
    stream_due = 0;
    proto_port_init(&telemetry_port, PROTO_SUPERVISOR_ID, &port_config, rx_entries,
                    sizeof rx_entries / sizeof rx_entries[0], rx_data, sizeof rx_data);

    U2MODE = 0;
    U2STA = 0;
    U2BRG = TELEMETRY_BRG;
    U2STAbits.URXISEL = 0;       /* interrupt on every received byte */
    U2STAbits.UTXISEL = 0;       /* interrupt whenever a FIFO slot frees */
    IFS1bits.U2RXIF = 0;
    IFS1bits.U2TXIF = 0;
    IPC6bits.U2RXIP = IPL_TELEMETRY_RX;
    IPC6bits.U2TXIP = IPL_TELEMETRY_TX;
    IEC1bits.U2RXIE = 1;
    IEC1bits.U2TXIE = 0;
    U2MODEbits.UARTEN = 1;
    U2STAbits.UTXEN = 1;
}

ISR(_U2RXInterrupt)
{
    IFS1bits.U2RXIF = 0;
    if (U2STAbits.OERR) {
        U2STAbits.OERR = 0;
        proto_port_isr_fault(&telemetry_port, ST_OVERRUN);
    }
    while (U2STAbits.URXDA) {
        if (U2STAbits.FERR) {
            (void)U2RXREG;
            proto_port_isr_fault(&telemetry_port, ST_FRAMING);
        } else {
            proto_port_isr_byte(&telemetry_port, (uint8_t)U2RXREG);
        }
    }
}

ISR(_U2TXInterrupt)
{
    uint8_t b;
    IFS1bits.U2TXIF = 0;
    while (!U2STAbits.UTXBF && tx_ring_get(&tx, &b)) {
        U2TXREG = b;
    }
    if (tx_ring_empty(&tx)) {
        IEC1bits.U2TXIE = 0;     /* restarted by the next packet */
    }
}

/* The sink of this port's replies: the packet straight into the ring. */
static uint8_t telemetry_reply(uint8_t cmd, const uint8_t *data, uint8_t n)
{
    if (!tx_ring_put_packet(&tx, PROTO_SUPERVISOR_ID, cmd, data, n)) {
        return 0;
    }
    if (!IEC1bits.U2TXIE) {
        IEC1bits.U2TXIE = 1;
        IFS1bits.U2TXIF = 1;     /* the first fill, from the main loop's side */
    }
    return 1;
}

/* Back-pressure: the next request is run only once the ring has room for the longest reply
 * (it waits in the queue meanwhile), so no reply is ever dropped for want of room. */
static uint8_t telemetry_ready(void)
{
    return (uint8_t)(tx_ring_room(&tx) >= SUPERVISOR_REPLY_PACKET_MAX);
}

void telemetry_poll(void)
{
    commands_set_sink(telemetry_reply);
    proto_port_poll_ready(&telemetry_port, telemetry_ready);
}

void telemetry_tick(uint32_t now_ms)
{
    if (commands_stream_mode == STREAM_OFF) {
        stream_due = 0;
        return;
    }
    if (now_ms % TELEMETRY_PERIOD_MS == 0u) {
        stream_due = 1;
    }
    if (stream_due) {
        /* a record the ring has no room for now (a long reply going out) goes a few ms
         * later, when it has: never dropped, never two at once */
        commands_set_sink(telemetry_reply);
        stream_due = (uint8_t)!commands_stream();
    }
}

void telemetry_isr_tick(void)
{
    proto_port_isr_tick(&telemetry_port);
}
