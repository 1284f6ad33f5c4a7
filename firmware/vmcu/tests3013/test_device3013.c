/* The dsPIC30F3013 as the supervisor uses it: reset values, UART2, UART1 on its alternate
 * pins, TMR1's 1 ms tick, OC1 as the motor controllers' clock, INT0 and CN17 on port F. */
#include <string.h>

#include "periph.h"
#include "t3013.h"
#include "target.h"
#include "proto_catalog.h"

#define FRAME_NS (10ull * 1000000000ull / PROTO_BAUD) /* 10 bits: 173611 ns at 57600 baud (BRG = 31) */

/* The last PIN event of the output `name`, and how many there are. */
static const vmcu_event_t *pin_event(const char *name, size_t *count)
{
    size_t n, k = 0;
    const vmcu_event_t *ev = vmcu_out_events(&n), *last = NULL;
    for (size_t i = 0; i < n; i++)
        if (ev[i].type == VMCU_EV_PIN && strcmp(ev[i].name, name) == 0) {
            last = &ev[i];
            k++;
        }
    if (count != NULL)
        *count = k;
    return last;
}

static void test_reset_values_are_the_data_sheets(void)
{
    CHECK_EQ(RCON, 0x0003); /* POR and BOR after power-on */
    CHECK_EQ(RCONbits.POR, 1);
    CHECK_EQ(TRISB, 0x03FF);
    CHECK_EQ(TRISC, 0xE000);
    CHECK_EQ(TRISD, 0x0300);
    CHECK_EQ(TRISF, 0x007C);
    CHECK_EQ(ADPCFG, 0x0000);
    CHECK_EQ(IPC4, 0x0004);
    CHECK_EQ(IPC6, 0x0044);
    CHECK_EQ(IPC10, 0x0400);
    CHECK_EQ(U2STA, 0x0110);
    CHECK_EQ(I2CCON, 0x1000);
    CHECK_EQ(I2CSTAT, 0x0000);
    uint16_t v = 0, addr = 0;
    CHECK(vmcu_reg_peek("I2CTRN", &v, &addr) == 0);
    CHECK_EQ(v, 0x00FF);
    CHECK_EQ(addr, 0x0202);
    CHECK(vmcu_reg_peek("IFS1.U2RXIF", &v, &addr) == 0);
    CHECK_EQ(addr, 0x0086);
    CHECK_EQ(vmcu_irq_find("_U2RXInterrupt"), vmcu_irq_find("U2RX"));
    CHECK(vmcu_irq_find("U2TX") >= 0);
    CHECK(vmcu_irq_find("SI2C") >= 0);
    CHECK(vmcu_irq_find("QEI") < 0); /* a 30F4012 source */
    CHECK(vmcu_device.uart(2) != NULL);
    CHECK(vmcu_device.uart(3) == NULL);
    /* Power-on: every observed output reported once, as inputs ("z"). */
    size_t n;
    const vmcu_event_t *clk = pin_event("clk", &n);
    CHECK(clk != NULL);
    CHECK_EQ(n, 1);
    CHECK_EQ(clk->a, VMCU_OUT_Z);
}

static struct {
    uint8_t byte[16];
    unsigned n;
} rx2;

static void u2rx_isr(void)
{
    IFS1bits.U2RXIF = 0;
    while (U2STAbits.URXDA && rx2.n < 16)
        rx2.byte[rx2.n++] = (uint8_t)U2RXREG;
}

static void test_uart2_receives_and_transmits_at_57600(void)
{
    rx2.n = 0;
    w_body[W_U2RX] = u2rx_isr;
    U2BRG = 31;
    U2MODEbits.UARTEN = 1;
    U2STAbits.UTXEN = 1;
    IFS1bits.U2TXIF = 0;
    IEC1bits.U2RXIE = 1;
    const uint8_t in[3] = {'@', '1', 'A'};
    CHECK(vmcu_uart_send(vmcu_device.uart(2), at_ns(1000), in, NULL, 3, PROTO_BAUD) == 0);
    run_until_ns(1000 + 3 * FRAME_NS + 1000);
    CHECK_EQ(rx2.n, 3);
    CHECK_EQ(rx2.byte[0], '@');
    CHECK_EQ(rx2.byte[2], 'A');
    CHECK_EQ(w_count[W_U2RX], 3); /* URXISEL 00: an interrupt per byte */
    vmcu_out_clear();
    U2TXREG = 'x';
    U2TXREG = 'y';
    uint64_t t0 = vmcu_cycles_to_ns(vmcu_now);
    run_until_ns(t0 + 3 * FRAME_NS);
    CHECK_EQ(count_events(VMCU_EV_UART_TX), 2);
    const vmcu_event_t *a = nth_event(VMCU_EV_UART_TX, 0), *b = nth_event(VMCU_EV_UART_TX, 1);
    CHECK_EQ(a->a, 2);
    CHECK_EQ(a->b, 'x');
    CHECK_EQ(b->b, 'y');
    CHECK_EQ(b->t - a->t, 10u * 16u * 32u); /* back to back, 10 bits of 16 (BRG + 1) cycles */
    CHECK_EQ(vmcu_pin_find("RF5")->out_state, VMCU_OUT_DRIVEN);
    /* The U2TX pin belongs to the UART while it transmits. */
    U2STAbits.UTXEN = 0;
    Idle();
    size_t n;
    const vmcu_event_t *tx2 = pin_event("tx2", &n);
    CHECK(tx2 != NULL);
    CHECK_EQ(tx2->a, VMCU_OUT_Z);
}

static unsigned rx1_n;
static uint8_t rx1_last;

static void u1rx_isr(void)
{
    IFS0bits.U1RXIF = 0;
    while (U1STAbits.URXDA) {
        rx1_last = (uint8_t)U1RXREG;
        rx1_n++;
    }
}

static void test_uart1_is_wired_on_its_alternate_pins(void)
{
    rx1_n = 0;
    w_body[W_U1RX] = u1rx_isr;
    U1BRG = 31;
    U1MODEbits.UARTEN = 1; /* ALTIO = 0: U1TX/U1RX on RF3/RF2, not where the bus is */
    U1STAbits.UTXEN = 1;
    IEC0bits.U1RXIE = 1;
    const uint8_t b = 'Q';
    vmcu_uart_send(vmcu_device.uart(1), at_ns(1000), &b, NULL, 1, PROTO_BAUD);
    U1TXREG = 'n';
    run_until_ns(1000 + 2 * FRAME_NS);
    CHECK_EQ(rx1_n, 0);
    CHECK_EQ(count_events(VMCU_EV_UART_TX), 0);
    CHECK_EQ(pin_event("tx", NULL)->a, VMCU_OUT_Z); /* RC13 stays an input */
    U1MODEbits.ALTIO = 1;                            /* U1ATX/U1ARX, pins 11/12 */
    Idle();
    CHECK_EQ(pin_event("tx", NULL)->a, VMCU_OUT_DRIVEN);
    vmcu_uart_send(vmcu_device.uart(1), vmcu_now, &b, NULL, 1, PROTO_BAUD);
    U1TXREG = 'a';
    run_until_ns(vmcu_cycles_to_ns(vmcu_now) + 2 * FRAME_NS);
    CHECK_EQ(rx1_n, 1);
    CHECK_EQ(rx1_last, 'Q');
    CHECK_EQ(count_events(VMCU_EV_UART_TX), 1);
    CHECK_EQ(nth_event(VMCU_EV_UART_TX, 0)->a, 1);
    CHECK_EQ(nth_event(VMCU_EV_UART_TX, 0)->b, 'a');
}

static unsigned t1_ticks;

static void t1_isr(void)
{
    IFS0bits.T1IF = 0;
    t1_ticks++;
    LATBbits.LATB5 ^= 1; /* the heartbeat line, as dsODO drives it */
}

static void test_tmr1_ticks_at_1khz(void)
{
    t1_ticks = 0;
    w_body[W_T1] = t1_isr;
    TRISBbits.TRISB5 = 0;
    PR1 = 29491 - 1; /* Fcy / 1000 = 29491.2: 29491 cycles at 1:1 (0.999993 ms) */
    T1CON = 0x8000;
    IEC0bits.T1IE = 1;
    run_until_ns(100000000);
    CHECK_EQ(t1_ticks, 100); /* 100 x 29491 = 2949100 <= 2949120 cycles */
    size_t n;
    pin_event("hb", &n);
    CHECK_EQ(n, 1 + 1 + 100); /* power-on "z", output low, then one per tick */
}

static void test_oc1_pwm_clock_is_reported_once_not_per_period(void)
{
    PR2 = 3;    /* (PR2 + 1) Tcy = 4 / 29.4912 MHz: 7.3728 MHz */
    OC1RS = 2;  /* 50 % */
    OC1R = 2;
    OC1CON = 0x0006; /* simple PWM on TMR2, no fault input */
    T2CON = 0x8000;
    run_until_ns(10000000);
    size_t n;
    const vmcu_event_t *clk = pin_event("clk", &n);
    /* "z" at power-on, low while PWM waits for TMR2, then "driven" once */
    CHECK_EQ(n, 3);
    CHECK_EQ(clk->a, VMCU_OUT_DRIVEN);
    CHECK_EQ(count_events(VMCU_EV_OC), 2);
    CHECK_EQ(nth_event(VMCU_EV_OC, 0)->b, VMCU_OUT_LOW);
    const vmcu_event_t *oc = nth_event(VMCU_EV_OC, 1);
    CHECK_EQ(oc->a, 1);
    CHECK_EQ(oc->b, VMCU_OUT_DRIVEN);
    CHECK_EQ(oc->c, 2);
    CHECK_EQ(oc->d, 3);
    CHECK_EQ(oc->count, 4); /* period in cycles: Fcy / 4 = 7372800 Hz */
    size_t total;
    vmcu_out_events(&total);
    CHECK(total < 20);
    CHECK(vmcu_stats.events < 10); /* 73 728 periods in 10 ms, and no event for them */
    CHECK_EQ(vmcu_pin_find("RB8")->out_state, VMCU_OUT_DRIVEN);
}

static void test_oc1_duty_change_takes_effect_at_the_period_boundary(void)
{
    PR2 = 999;
    OC1RS = 500;
    OC1R = 500;
    OC1CON = 0x0006;
    T2CON = 0x8000;
    run_until_ns(100000);
    vmcu_out_clear();
    OC1RS = 250;
    uint64_t t0 = vmcu_now;
    Idle();
    CHECK_EQ(OC1R, 500); /* still this period's */
    run_until_ns(vmcu_cycles_to_ns(t0) + 40000); /* more than one period (1000 cycles) */
    CHECK_EQ(OC1R, 250);
    CHECK_EQ(count_events(VMCU_EV_OC), 1);
    const vmcu_event_t *oc = nth_event(VMCU_EV_OC, 0);
    CHECK_EQ(oc->c, 250);
    CHECK_EQ(oc->t % 1000u, 0); /* TMR2 started at 0: periods start at multiples of 1000 */
    OC1R = 7; /* read-only in PWM mode */
    Idle();
    CHECK_EQ(OC1R, 250);
    OC1RS = 0; /* 0 %: the pin is low */
    run_until_ns(vmcu_cycles_to_ns(vmcu_now) + 40000);
    CHECK_EQ(pin_event("clk", NULL)->a, VMCU_OUT_LOW);
    OC1RS = 1000; /* more than PR2: 100 %, high */
    run_until_ns(vmcu_cycles_to_ns(vmcu_now) + 40000);
    CHECK_EQ(pin_event("clk", NULL)->a, VMCU_OUT_HIGH);
    OC1RS = 500;
    run_until_ns(vmcu_cycles_to_ns(vmcu_now) + 40000);
    CHECK_EQ(pin_event("clk", NULL)->a, VMCU_OUT_DRIVEN);
    OC1CON = 0; /* off: the port has the pin again (an input) */
    Idle();
    CHECK_EQ(pin_event("clk", NULL)->a, VMCU_OUT_Z);
    CHECK_EQ(nth_event(VMCU_EV_OC, count_events(VMCU_EV_OC) - 1)->count, 0);
}

static void test_oc1_single_and_toggle_compare_modes(void)
{
    PR2 = 0xFFFF;
    OC1R = 1000;
    OC1CON = 0x0001; /* low now, high at the match */
    T2CON = 0x8000;
    Idle();
    CHECK_EQ(pin_event("clk", NULL)->a, VMCU_OUT_LOW);
    run_until_ns(vmcu_cycles_to_ns(999));
    CHECK_EQ(IFS0bits.OC1IF, 0);
    run_until_ns(vmcu_cycles_to_ns(1001));
    CHECK_EQ(IFS0bits.OC1IF, 1);
    const vmcu_event_t *clk = pin_event("clk", NULL);
    CHECK_EQ(clk->a, VMCU_OUT_HIGH);
    CHECK_EQ(clk->t, 1000);
    run_until_ns(10000000); /* a single compare: the later matches change nothing */
    CHECK_EQ(pin_event("clk", NULL)->t, 1000);
    /* Toggle mode: every match flips the pin and sets OC1IF. */
    OC1CON = 0;
    T2CON = 0;
    TMR2 = 0;
    PR2 = 999;
    OC1R = 100;
    OC1CON = 0x0003;
    IFS0bits.OC1IF = 0; /* still set by the single compare */
    IEC0bits.OC1IE = 1;
    vmcu_out_clear();
    vmcu_time_t t0 = vmcu_now;
    T2CON = 0x8000;
    run_until_ns(vmcu_cycles_to_ns(t0 + 10 * 1000 + 500));
    size_t n;
    pin_event("clk", &n);
    CHECK_EQ(n, 11); /* matches at TMR2 = 100 of eleven periods, each a toggle */
    CHECK_EQ(w_count[W_OC1], 11);
    CHECK_EQ(pin_event("clk", NULL)->a, VMCU_OUT_HIGH);
}

static void test_int0_is_on_rf6_and_cn17_on_rf4_with_its_pullup(void)
{
    INTCON2bits.INT0EP = 0;
    vmcu_input_pin(at_ns(1000), vmcu_board_pin("RF6"), 1);
    run_until_ns(2000);
    CHECK_EQ(IFS0bits.INT0IF, 1);
    CHECK_EQ(PORTFbits.RF4, 0);
    CNPU2bits.CN17PUE = 1; /* CN17 is in the second register pair */
    CHECK_EQ(PORTFbits.RF4, 1);
    CNEN2bits.CN17IE = 1;
    vmcu_input_pin(at_ns(3000), vmcu_board_pin("RF4"), 0);
    run_until_ns(4000);
    CHECK_EQ(IFS0bits.CNIF, 1);
    CHECK_EQ(PORTFbits.RF4, 0);
}

static void test_obstacle_input_reads_once_rb0_is_digital(void)
{
    vmcu_input_pin(at_ns(1000), vmcu_board_pin("obstacle"), 1);
    run_until_ns(2000);
    CHECK_EQ(PORTBbits.RB0, 0); /* AN0 is analog after reset */
    ADPCFGbits.PCFG0 = 1;
    CHECK_EQ(PORTBbits.RB0, 1);
    /* The outputs work whatever ADPCFG says. */
    TRISBbits.TRISB1 = 0;
    LATBbits.LATB1 = 1;
    Idle();
    CHECK_EQ(pin_event("cs1", NULL)->a, VMCU_OUT_HIGH);
}

void test_3013_device_register(void)
{
    vtest_add("reset_values_are_the_data_sheets", test_reset_values_are_the_data_sheets);
    vtest_add("uart2_receives_and_transmits_at_57600", test_uart2_receives_and_transmits_at_57600);
    vtest_add("uart1_is_wired_on_its_alternate_pins", test_uart1_is_wired_on_its_alternate_pins);
    vtest_add("tmr1_ticks_at_1khz", test_tmr1_ticks_at_1khz);
    vtest_add("oc1_pwm_clock_is_reported_once_not_per_period",
              test_oc1_pwm_clock_is_reported_once_not_per_period);
    vtest_add("oc1_duty_change_takes_effect_at_the_period_boundary",
              test_oc1_duty_change_takes_effect_at_the_period_boundary);
    vtest_add("oc1_single_and_toggle_compare_modes", test_oc1_single_and_toggle_compare_modes);
    vtest_add("int0_is_on_rf6_and_cn17_on_rf4_with_its_pullup",
              test_int0_is_on_rf6_and_cn17_on_rf4_with_its_pullup);
    vtest_add("obstacle_input_reads_once_rb0_is_digital",
              test_obstacle_input_reads_once_rb0_is_digital);
}
