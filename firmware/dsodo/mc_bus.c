#include "mc_bus.h"

#include "commands.h"
#include "timebase.h"

enum { BUS_IDLE = 0, BUS_AWAIT_REPLY = 1, BUS_GUARD = 2 };

volatile uint16_t mc_bus_timeouts;

/* The request on the wire: its bytes, sent by the TX interrupt from out[tx_pos] on. One
 * request at a time, so no ring: the next one starts once these are out. */
static uint8_t out[MC_REQUEST_MAX + 5u];
static uint8_t out_len;                  /* written by the main loop while the TX is idle */
static volatile uint8_t tx_pos;          /* written by the TX ISR while it sends */
static proto_queue_t rxq;                /* layer 2 of the return wire */
static volatile uint16_t rxq_entries[MC_BUS_RX_QUEUE];
static proto_rx_t rx;                    /* layer 3 */
static uint8_t rx_data[MC_REPLY_LEN_MAX]; /* what it keeps of a reply */
typedef char rx_queue_size_ok[PROTO_QUEUE_SIZE_OK(MC_BUS_RX_QUEUE) ? 1 : -1];
static uint8_t line_id[MC_COUNT];
static uint8_t state;
static uint8_t current_cmd;              /* the transaction's: its replies carry it */
static uint8_t line;                     /* the controller whose reply is awaited */
static uint8_t pending;                  /* lines still to answer after it */
static volatile uint8_t guard_over;      /* set by the guard's end (TMR2 ISR) */
static volatile uint8_t ticks;           /* counted by the tick ISR */
static uint8_t ticks_seen;
static uint8_t waited;                   /* ticks the current reply has been awaited */

static void tx_enable(uint8_t which, uint8_t level)
{
    if (which == MC_RIGHT) {
        TXEN1 = level;
    } else if (which == MC_LEFT) {
        TXEN2 = level;
    }
}

void mc_bus_select(uint8_t which, uint8_t level)
{
    if (which == MC_RIGHT) {
        CS1 = level;
    } else if (which == MC_LEFT) {
        CS2 = level;
    }
}

void mc_bus_set_id(uint8_t which, uint8_t id)
{
    if (which < MC_COUNT) {
        line_id[which] = id;
    }
}

void mc_bus_init(void)
{
    state = BUS_IDLE;
    guard_over = 0;
    ticks = 0;
    ticks_seen = 0;
    mc_bus_timeouts = 0;
    current_cmd = 0;
    line_id[MC_RIGHT] = PROTO_STARTUP_ID;
    line_id[MC_LEFT] = PROTO_STARTUP_ID;
    out_len = 0;
    tx_pos = 0;
    proto_queue_init(&rxq, rxq_entries, MC_BUS_RX_QUEUE);
    proto_rx_setup(&rx, rx_data, sizeof rx_data);

    CS1 = 0;
    CS2 = 0;
    TXEN1 = 0;
    TXEN2 = 0;
    TRISBbits.TRISB1 = 0;
    TRISBbits.TRISB2 = 0;
    TRISBbits.TRISB3 = 0;
    TRISBbits.TRISB4 = 0;

    U1MODE = 0;
    U1STA = 0;
    U1BRG = MC_BUS_BRG;
    U1MODEbits.ALTIO = 1;        /* U1ATX / U1ARX, pins 11 and 12 */
    U1STAbits.URXISEL = 0;       /* interrupt on every received byte */
    U1STAbits.UTXISEL = 1;       /* interrupt when the TX buffer empties: the last byte of a
                                    request is then in the shift register */
    IFS0bits.U1RXIF = 0;
    IFS0bits.U1TXIF = 0;
    IPC2bits.U1RXIP = IPL_MC_RX;
    IPC2bits.U1TXIP = IPL_MC_TX;
    IEC0bits.U1RXIE = 1;
    IEC0bits.U1TXIE = 0;
    U1MODEbits.UARTEN = 1;
    U1STAbits.UTXEN = 1;         /* the supervisor always drives its own TX */
}

/* The TX interrupt has handed every byte of out[] to the UART. */
static uint8_t tx_done(void)
{
    return (uint8_t)(tx_pos >= out_len);
}

uint8_t mc_bus_idle(void)
{
    return state == BUS_IDLE && tx_done();
}

void mc_bus_isr_tick(void)
{
    ticks++;
}

void mc_bus_isr_guard(void)
{
    if (state == BUS_GUARD) {
        tx_enable(line, 1);
        guard_over = 1;
    }
}

ISR(_U1RXInterrupt)
{
    IFS0bits.U1RXIF = 0;
    if (U1STAbits.OERR) {
        U1STAbits.OERR = 0;
        (void)proto_queue_put(&rxq, PROTO_Q_FAULT_ENTRY(ST_OVERRUN));
    }
    while (U1STAbits.URXDA) {
        if (U1STAbits.FERR) {
            (void)U1RXREG;
            (void)proto_queue_put(&rxq, PROTO_Q_FAULT_ENTRY(ST_FRAMING));
        } else {
            (void)proto_queue_put(&rxq, (uint16_t)(uint8_t)U1RXREG);
        }
    }
}

ISR(_U1TXInterrupt)
{
    uint8_t pos = tx_pos;

    IFS0bits.U1TXIF = 0;
    while (!U1STAbits.UTXBF && pos < out_len) {
        U1TXREG = out[pos];
        pos++;
    }
    tx_pos = pos;
    if (pos >= out_len) {
        IEC0bits.U1TXIE = 0;     /* restarted by the next request */
    }
}

/* The lowest line in a mask. */
static uint8_t first_line(uint8_t mask)
{
    return (mask & MC_LINE(MC_RIGHT)) ? MC_RIGHT : MC_LEFT;
}

static void start(const mc_request_t *r)
{
    uint8_t answer = (uint8_t)(r->answer & MC_BOTH);

    current_cmd = r->cmd;
    /* n <= MC_REQUEST_MAX (motors_next_request): the packet fits out[] */
    out_len = proto_encode(out, r->id, r->cmd, r->data, r->n);
    tx_pos = 0;
    if (answer != MC_NO_REPLY) {
        /* The first controller's enable rises a guard after the request starts: the wire
         * has been released for that long, and no controller can answer before the request
         * is complete (5 bytes, 868 us). */
        line = first_line(answer);
        pending = (uint8_t)(answer & (uint8_t)~MC_LINE(line));
        waited = 0;
        guard_over = 0;
        proto_rx_init(&rx);
        state = BUS_GUARD;
        timebase_guard((uint16_t)MC_GUARD_CYCLES);
    }
    /* The previous request's bytes are all out (tx_done): the TX interrupt is off, and the
     * first fill is ours. */
    IEC0bits.U1TXIE = 1;
    IFS0bits.U1TXIF = 1;
}

/* The awaited controller is done (reply or timeout): release the wire, then hand it to the
 * next one after the guard, or end the transaction. */
static void next_line(void)
{
    IEC0bits.T2IE = 0;           /* the guard's ISR raises enables too */
    tx_enable(line, 0);
    IEC0bits.T2IE = 1;
    if (pending != 0) {
        line = first_line(pending);
        pending = (uint8_t)(pending & (uint8_t)~MC_LINE(line));
        waited = 0;
        guard_over = 0;
        proto_rx_init(&rx);
        state = BUS_GUARD;
        timebase_guard((uint16_t)MC_GUARD_CYCLES);
    } else {
        state = BUS_IDLE;
    }
}

static void on_packet(void)
{
    if (state == BUS_AWAIT_REPLY && rx.id == line_id[line] && rx.cmd == current_cmd) {
        motors_on_reply(line, &rx); /* before next_line() starts framing the next reply */
        next_line();
    }
}

void mc_bus_service(void)
{
    mc_request_t next;
    uint16_t entry;
    int8_t r;
    uint8_t now = ticks;

    if (state == BUS_GUARD && guard_over) {
        state = BUS_AWAIT_REPLY;
    }
    while (proto_queue_get(&rxq, &entry)) {
        if (entry & PROTO_Q_FAULT) {
            r = proto_rx_fault(&rx, (int8_t)(uint8_t)entry);
        } else {
            r = proto_rx_byte(&rx, (uint8_t)entry);
        }
        if (r == PROTO_RX_PACKET) {
            on_packet();
        } else if (r < 0) {
            proto_status_set(&odo_status, r);
        }
    }
    while (ticks_seen != now) {
        ticks_seen++;
        r = proto_rx_tick(&rx);
        if (r < 0) {
            proto_status_set(&odo_status, r);
        }
        if (state != BUS_IDLE && ++waited >= MC_REPLY_TIMEOUT_TICKS + 2u) {
            /* +2: the request itself (5 bytes, under 1 ms) and tick granularity */
            mc_bus_timeouts++;
            proto_status_set(&odo_status, ST_TIMEOUT);
            motors_on_timeout(line, current_cmd);
            next_line();
        }
    }
    if (state == BUS_IDLE && tx_done() && motors_next_request(&next)) {
        start(&next);
    }
}
