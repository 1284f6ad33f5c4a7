/* UART1: overrun, framing and parity errors, break, interrupt modes, line-rate transmit. */
#include "periph.h"
#include "target.h"
#include "vtest.h"
#include "proto_catalog.h"

void vtest_add(const char *name, void (*fn)(void));
void test_uart_register(void);

#define FRAME_NS (10ull * 1000000000ull / PROTO_BAUD) /* 10 bits: 173611 ns at 57600 baud (BRG = 31) */

static struct {
    uint16_t byte[16];
    uint8_t ferr[16], perr[16];
    unsigned n;
    unsigned oerr_seen;
} rx;

static void uart_on(void)
{
    U1BRG = 31;
    U1MODE = 0;
    U1MODEbits.ALTIO = 1;
    U1MODEbits.UARTEN = 1;
    U1STA = 0;
    IFS0bits.U1RXIF = 0;
    IEC0bits.U1RXIE = 1;
    rx.n = 0;
    rx.oerr_seen = 0;
}

/* A receive ISR as a firmware writes it: drain the FIFO, noting errors, then clear OERR. */
static void rx_isr(void)
{
    IFS0bits.U1RXIF = 0;
    while (U1STAbits.URXDA && rx.n < 16) {
        rx.ferr[rx.n] = (uint8_t)U1STAbits.FERR;
        rx.perr[rx.n] = (uint8_t)U1STAbits.PERR;
        rx.byte[rx.n++] = U1RXREG;
    }
    if (U1STAbits.OERR) {
        rx.oerr_seen++;
        U1STAbits.OERR = 0;
    }
}

static struct vmcu_uart *u1(void)
{
    return vmcu_device.uart(1);
}

static void test_oerr_set_after_fifth_byte_while_rx_interrupt_held_off(void)
{
    uart_on();
    isr_body[V_U1RX] = rx_isr;
    vmcu_irq_hold(vmcu_irq_find("U1RX"), 0, at_ns(2000000));
    const uint8_t six[6] = {'1', '2', '3', '4', '5', '6'};
    CHECK(vmcu_uart_send(u1(), 0, six, NULL, 6, PROTO_BAUD) == 0);
    run_until_ns(4 * FRAME_NS + FRAME_NS / 2); /* four bytes in: FIFO full, no overrun */
    CHECK_EQ(U1STAbits.OERR, 0);
    CHECK_EQ(U1STAbits.URXDA, 1);
    run_until_ns(5 * FRAME_NS + 100);          /* the fifth stop bit is complete */
    CHECK_EQ(U1STAbits.OERR, 1);
    CHECK_EQ(rx.n, 0);                         /* the ISR is still held off */
    run_until_ns(1999000);
    CHECK_EQ(U1STAbits.OERR, 1);
    run_until_ns(2000100);                     /* the hold ends: the ISR drains and clears */
    CHECK_EQ(rx.n, 4);
    CHECK_EQ(rx.byte[3], '4');
    CHECK_EQ(rx.oerr_seen, 1);
    CHECK_EQ(U1STAbits.OERR, 0);
    CHECK_EQ(U1STAbits.URXDA, 0);
    const uint8_t more[2] = {'7', '8'};        /* reception runs again once OERR is clear */
    vmcu_uart_send(u1(), vmcu_now, more, NULL, 2, PROTO_BAUD);
    run_until_ns(2000100 + 3 * FRAME_NS);
    CHECK_EQ(rx.n, 6);
    CHECK_EQ(rx.byte[4], '7');
}

static void test_reception_stays_stopped_until_oerr_is_cleared(void)
{
    uart_on(); /* no ISR body: the interrupt only clears its flag, nothing reads the FIFO */
    const uint8_t bytes[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    vmcu_uart_send(u1(), 0, bytes, NULL, 8, PROTO_BAUD);
    run_until_ns(9 * FRAME_NS);
    CHECK_EQ(U1STAbits.OERR, 1);
    CHECK_EQ(U1RXREG, 1);
    CHECK_EQ(U1RXREG, 2);
    CHECK_EQ(U1RXREG, 3);
    CHECK_EQ(U1RXREG, 4); /* bytes 5..8 were lost, the FIFO kept 1..4 */
    CHECK_EQ(U1STAbits.URXDA, 0);
    const uint8_t late = 9;
    vmcu_uart_send(u1(), vmcu_now, &late, NULL, 1, PROTO_BAUD);
    run_until_ns(11 * FRAME_NS);
    CHECK_EQ(U1STAbits.URXDA, 0); /* still stopped: OERR is set */
    U1STAbits.OERR = 0;
    vmcu_uart_send(u1(), at_ns(11 * FRAME_NS), &late, NULL, 1, PROTO_BAUD);
    run_until_ns(12 * FRAME_NS + 1000);
    CHECK_EQ(U1STAbits.URXDA, 1);
    CHECK_EQ(U1RXREG, 9);
}

static void test_ferr_flags_only_the_byte_received_with_a_framing_error(void)
{
    uart_on();
    isr_body[V_U1RX] = rx_isr;
    const uint8_t bytes[3] = {'A', 'B', 'C'};
    const uint8_t flags[3] = {0, VMCU_RXF_FRAMING, 0};
    vmcu_uart_send(u1(), 0, bytes, flags, 3, PROTO_BAUD);
    run_until_ns(4 * FRAME_NS);
    CHECK_EQ(rx.n, 3);
    CHECK_EQ(rx.byte[1], 'B');
    CHECK_EQ(rx.ferr[0], 0);
    CHECK_EQ(rx.ferr[1], 1);
    CHECK_EQ(rx.ferr[2], 0);
}

static void test_break_reads_as_zero_with_ferr(void)
{
    uart_on();
    isr_body[V_U1RX] = rx_isr;
    const uint8_t b = 'x', f = VMCU_RXF_BREAK;
    vmcu_uart_send(u1(), 0, &b, &f, 1, PROTO_BAUD);
    run_until_ns(2 * FRAME_NS);
    CHECK_EQ(rx.n, 1);
    CHECK_EQ(rx.byte[0], 0);
    CHECK_EQ(rx.ferr[0], 1);
}

static void test_parity_error_flagged_only_in_a_parity_mode(void)
{
    uart_on();
    isr_body[V_U1RX] = rx_isr;
    const uint8_t b[2] = {'p', 'q'}, f[2] = {VMCU_RXF_PARITY, VMCU_RXF_PARITY};
    vmcu_uart_send(u1(), 0, b, f, 1, PROTO_BAUD);
    run_until_ns(2 * FRAME_NS);
    CHECK_EQ(rx.n, 1);
    CHECK_EQ(rx.perr[0], 0); /* 8N1: there is no parity bit to be wrong */
    U1MODEbits.PDSEL = 1;    /* 8E1 */
    vmcu_uart_send(u1(), vmcu_now, b + 1, f + 1, 1, PROTO_BAUD);
    run_until_ns(4 * FRAME_NS);
    CHECK_EQ(rx.n, 2);
    CHECK_EQ(rx.perr[1], 1);
}

static void test_sender_four_percent_off_gives_framing_errors(void)
{
    uart_on();
    isr_body[V_U1RX] = rx_isr;
    const uint8_t b[2] = {'s', 't'};
    vmcu_uart_send(u1(), 0, b, NULL, 1, PROTO_BAUD * 104u / 100u);
    vmcu_uart_send(u1(), 0, b + 1, NULL, 1, PROTO_BAUD * 102u / 100u);
    run_until_ns(3 * FRAME_NS);
    CHECK_EQ(rx.n, 2);
    CHECK_EQ(rx.ferr[0], 1);
    CHECK_EQ(rx.ferr[1], 0); /* 2 % is within the receiver's tolerance */
}

static unsigned rx_irqs;
static void count_rx_isr(void)
{
    rx_irqs++;
    IFS0bits.U1RXIF = 0;
}

static void test_urxisel_3_interrupts_when_the_fifo_is_full(void)
{
    uart_on();
    U1STAbits.URXISEL = 3;
    rx_irqs = 0;
    isr_body[V_U1RX] = count_rx_isr;
    const uint8_t b[4] = {1, 2, 3, 4};
    vmcu_uart_send(u1(), 0, b, NULL, 4, PROTO_BAUD);
    run_until_ns(3 * FRAME_NS + 1000);
    CHECK_EQ(rx_irqs, 0);
    run_until_ns(4 * FRAME_NS + 1000);
    CHECK_EQ(rx_irqs, 1);
}

static void test_tx_bytes_leave_at_line_rate_ten_bit_times_apart(void)
{
    uart_on();
    U1STAbits.UTXEN = 1;
    U1TXREG = 'a';
    U1TXREG = 'b';
    U1TXREG = 'b'; /* the same value again is a second byte */
    CHECK_EQ(U1STAbits.TRMT, 0);
    run_until_ns(4 * FRAME_NS);
    CHECK_EQ(count_events(VMCU_EV_UART_TX), 3);
    const vmcu_event_t *e0 = nth_event(VMCU_EV_UART_TX, 0), *e1 = nth_event(VMCU_EV_UART_TX, 1),
                       *e2 = nth_event(VMCU_EV_UART_TX, 2);
    CHECK_EQ(e0->b, 'a');
    CHECK_EQ(e2->b, 'b');
    CHECK_EQ(e1->t - e0->t, 10 * 16 * 32); /* 10 bits of 16 (BRG + 1) cycles */
    CHECK_EQ(vmcu_cycles_to_ns(e1->t) - vmcu_cycles_to_ns(e0->t), FRAME_NS);
    CHECK_EQ(U1STAbits.TRMT, 1);
}

static void test_tx_fifo_full_sets_utxbf_and_drops_a_sixth_write(void)
{
    uart_on();
    U1STAbits.UTXEN = 1;
    for (int i = 0; i < 6; i++) {
        if (i == 5)
            CHECK_EQ(U1STAbits.UTXBF, 1); /* one in the shift register, four in the FIFO */
        U1TXREG = (unsigned)('0' + i);
    }
    run_until_ns(8 * FRAME_NS);
    CHECK_EQ(count_events(VMCU_EV_UART_TX), 5);
}

static void test_tx_pin_driven_only_with_uarten_and_utxen(void)
{
    TRISCbits.TRISC13 = 1;
    uart_on();
    run_until_ns(1000);
    vmcu_pin_t *tx = vmcu_board_pin("tx");
    CHECK_EQ(tx->out_state, VMCU_OUT_Z);
    U1STAbits.UTXEN = 1;
    run_until_ns(2000);
    CHECK_EQ(tx->out_state, VMCU_OUT_DRIVEN);
    U1STAbits.UTXEN = 0;
    run_until_ns(3000);
    CHECK_EQ(tx->out_state, VMCU_OUT_Z);
    const vmcu_event_t *last = nth_event(VMCU_EV_PIN, count_events(VMCU_EV_PIN) - 1);
    CHECK(last != NULL);
    CHECK_EQ(last->a, VMCU_OUT_Z);
}

static void test_enabling_the_transmitter_sets_u1txif(void)
{
    uart_on();
    IFS0bits.U1TXIF = 0;
    U1STAbits.UTXEN = 1;
    CHECK_EQ(IFS0bits.U1TXIF, 1);
}

static unsigned tx_irqs;
static void count_tx_isr(void)
{
    tx_irqs++;
    IFS0bits.U1TXIF = 0;
}

static void test_utxisel_1_interrupts_only_when_the_fifo_empties(void)
{
    uart_on();
    U1STAbits.UTXISEL = 1;
    U1STAbits.UTXEN = 1;
    IFS0bits.U1TXIF = 0; /* the enable set it */
    tx_irqs = 0;
    isr_body[V_U1TX] = count_tx_isr;
    IEC0bits.U1TXIE = 1;
    U1TXREG = 'x'; /* straight to the shift register: the FIFO is empty again */
    U1TXREG = 'y';
    U1TXREG = 'z';
    run_until_ns(FRAME_NS / 2);
    CHECK_EQ(tx_irqs, 1);
    run_until_ns(FRAME_NS + FRAME_NS / 2); /* 'y' moves, 'z' still waits: no interrupt */
    CHECK_EQ(tx_irqs, 1);
    run_until_ns(2 * FRAME_NS + FRAME_NS / 2); /* 'z' moves: the FIFO is empty */
    CHECK_EQ(tx_irqs, 2);
}

static void test_loopback_feeds_transmitted_bytes_to_the_receiver(void)
{
    uart_on();
    isr_body[V_U1RX] = rx_isr;
    U1MODEbits.LPBACK = 1;
    U1STAbits.UTXEN = 1;
    U1TXREG = 'L';
    run_until_ns(2 * FRAME_NS);
    CHECK_EQ(rx.n, 1);
    CHECK_EQ(rx.byte[0], 'L');
    CHECK_EQ(count_events(VMCU_EV_UART_TX), 0); /* nothing left on the wire */
}

void test_uart_register(void)
{
    vtest_add("utxisel_1_interrupts_only_when_the_fifo_empties",
              test_utxisel_1_interrupts_only_when_the_fifo_empties);
    vtest_add("loopback_feeds_transmitted_bytes_to_the_receiver",
              test_loopback_feeds_transmitted_bytes_to_the_receiver);
    vtest_add("oerr_set_after_fifth_byte_while_rx_interrupt_held_off",
              test_oerr_set_after_fifth_byte_while_rx_interrupt_held_off);
    vtest_add("reception_stays_stopped_until_oerr_is_cleared",
              test_reception_stays_stopped_until_oerr_is_cleared);
    vtest_add("ferr_flags_only_the_byte_received_with_a_framing_error",
              test_ferr_flags_only_the_byte_received_with_a_framing_error);
    vtest_add("break_reads_as_zero_with_ferr", test_break_reads_as_zero_with_ferr);
    vtest_add("parity_error_flagged_only_in_a_parity_mode",
              test_parity_error_flagged_only_in_a_parity_mode);
    vtest_add("sender_four_percent_off_gives_framing_errors",
              test_sender_four_percent_off_gives_framing_errors);
    vtest_add("urxisel_3_interrupts_when_the_fifo_is_full",
              test_urxisel_3_interrupts_when_the_fifo_is_full);
    vtest_add("tx_bytes_leave_at_line_rate_ten_bit_times_apart",
              test_tx_bytes_leave_at_line_rate_ten_bit_times_apart);
    vtest_add("tx_fifo_full_sets_utxbf_and_drops_a_sixth_write",
              test_tx_fifo_full_sets_utxbf_and_drops_a_sixth_write);
    vtest_add("tx_pin_driven_only_with_uarten_and_utxen",
              test_tx_pin_driven_only_with_uarten_and_utxen);
    vtest_add("enabling_the_transmitter_sets_u1txif", test_enabling_the_transmitter_sets_u1txif);
}
