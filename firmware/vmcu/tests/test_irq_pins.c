/* INTx edges, CN, priorities, holds, storms, traps-free chaining, determinism, SFR sync. */
#include <string.h>

#include "periph.h"
#include "target.h"
#include "vtest.h"
#include "proto_catalog.h"

void vtest_add(const char *name, void (*fn)(void));
void test_irq_pins_register(void);

static void test_int0_rising_and_int1_falling_edges_per_intxep(void)
{
    INTCON2bits.INT0EP = 0;
    INTCON2bits.INT1EP = 1;
    vmcu_input_pin(at_ns(1000), vmcu_board_pin("heartbeat"), 1);
    vmcu_input_pin(at_ns(1000), vmcu_board_pin("txen"), 1);
    run_until_ns(2000);
    CHECK_EQ(IFS0bits.INT0IF, 1); /* rising edge on RE8 */
    CHECK_EQ(IFS1bits.INT1IF, 0); /* INT1 waits for a falling edge */
    IFS0bits.INT0IF = 0;
    vmcu_input_pin(at_ns(3000), vmcu_board_pin("heartbeat"), 0);
    vmcu_input_pin(at_ns(3000), vmcu_board_pin("txen"), 0);
    run_until_ns(4000);
    CHECK_EQ(IFS0bits.INT0IF, 0);
    CHECK_EQ(IFS1bits.INT1IF, 1);
}

static void test_cn_sets_cnif_on_any_change_of_an_enabled_digital_pin(void)
{
    vmcu_pin_t *cs = vmcu_board_pin("cs");
    vmcu_input_pin(at_ns(1000), cs, 1); /* RB3 still analog: nothing */
    run_until_ns(2000);
    CHECK_EQ(IFS0bits.CNIF, 0);
    CHECK_EQ(PORTBbits.RB3, 0);
    ADPCFG = 0xFFFF;
    CHECK_EQ(PORTBbits.RB3, 1);
    IFS0bits.CNIF = 0;
    vmcu_input_pin(at_ns(3000), cs, 0); /* digital, but CN5 not enabled */
    run_until_ns(4000);
    CHECK_EQ(IFS0bits.CNIF, 0);
    CNEN1bits.CN5IE = 1;
    vmcu_input_pin(at_ns(5000), cs, 1);
    run_until_ns(6000);
    CHECK_EQ(IFS0bits.CNIF, 1);
    IFS0bits.CNIF = 0;
    vmcu_input_pin(at_ns(7000), cs, 0); /* the falling change notifies too */
    run_until_ns(8000);
    CHECK_EQ(IFS0bits.CNIF, 1);
}

static void test_higher_ipc_priority_runs_first_then_natural_order(void)
{
    IPC0bits.INT0IP = 3;
    IPC0bits.T1IP = 6;
    IPC2bits.U1RXIP = 3;
    IEC0bits.INT0IE = 1;
    IEC0bits.T1IE = 1;
    IEC0bits.U1RXIE = 1;
    /* All three pending at once (software-set flags raise interrupts as on silicon). */
    IFS0bits.U1RXIF = 1;
    IFS0bits.INT0IF = 1;
    IFS0bits.T1IF = 1;
    Idle();
    CHECK_EQ(isr_count, 3);
    CHECK_EQ(isr_order[0], V_T1);   /* priority 6 */
    CHECK_EQ(isr_order[1], V_INT0); /* priority 3, natural order 0 */
    CHECK_EQ(isr_order[2], V_U1RX); /* priority 3, natural order 9 */
}

/* A division by zero is the math error trap: INTCON1.MATHERR, the handler at once at a
 * level above every interrupt (SR.IPL 7 and CORCON.IPL3 while it runs), and the code goes on
 * after the divide, which the host would have ended with SIGFPE. */
static volatile int divisor;
static volatile uint16_t trap_sr, trap_corcon, trap_intcon1;

static void math_error_body(void)
{
    trap_sr = SR;
    trap_corcon = CORCON;
    trap_intcon1 = INTCON1;
    INTCON1bits.MATHERR = 0;
}

static void test_a_division_by_zero_is_the_math_error_trap(void)
{
    isr_body[V_MATH] = math_error_body;
    volatile int dividend = 1000;
    divisor = 0;
    volatile int q = 7;
    q = dividend / divisor;
    (void)q;
    CHECK_EQ(isr_count, 1);
    CHECK_EQ(isr_order[0], V_MATH);
    CHECK(trap_intcon1 & 0x0010u);   /* MATHERR */
    CHECK_EQ((trap_sr >> 5) & 7u, 7); /* level 11: IPL 7 ... */
    CHECK(trap_corcon & 0x0008u);    /* ... and IPL3 */
    CHECK_EQ(INTCON1bits.MATHERR, 0);
    CHECK_EQ(SRbits.IPL, 0);        /* RETFIE restored the CPU priority */
    CHECK_EQ(CORCONbits.IPL3, 0);
    divisor = 8;
    CHECK_EQ(dividend / divisor, 125); /* the check lets a divide with a divisor through */
    CHECK_EQ(isr_count, 1);
    isr_body[V_MATH] = NULL;
}

static void test_cpu_ipl_masks_interrupts_at_or_below_it(void)
{
    IPC0bits.INT0IP = 4;
    IEC0bits.INT0IE = 1;
    SRbits.IPL = 4;
    IFS0bits.INT0IF = 1;
    run_until_ns(10000);
    CHECK_EQ(isr_count, 0);
    SRbits.IPL = 3;
    Idle();
    CHECK_EQ(isr_count, 1);
}

static void test_priority_zero_disables_a_source(void)
{
    IPC0bits.T1IP = 0;
    IEC0bits.T1IE = 1;
    IFS0bits.T1IF = 1;
    run_until_ns(10000);
    CHECK_EQ(isr_count, 0);
}

static vmcu_time_t int0_seen_at;
static void int0_time_isr(void)
{
    IFS0bits.INT0IF = 0;
    int0_seen_at = vmcu_now;
}

static void test_hold_irq_defers_dispatch_to_the_end_of_the_window(void)
{
    isr_body[V_INT0] = int0_time_isr;
    IEC0bits.INT0IE = 1;
    vmcu_irq_hold(vmcu_irq_find("_INT0Interrupt"), at_ns(0), at_ns(500000));
    vmcu_input_pin(at_ns(100000), vmcu_board_pin("heartbeat"), 1);
    run_until_ns(400000);
    CHECK_EQ(isr_count, 0);
    CHECK_EQ(IFS0bits.INT0IF, 1);
    run_until_ns(600000);
    CHECK_EQ(isr_count, 1);
    CHECK_EQ(int0_seen_at, at_ns(500000));
}

static void never_clears(void)
{
}

static void storm(void)
{
    isr_body[V_T3] = never_clears;
    IEC0bits.T3IE = 1;
    IFS0bits.T3IF = 1;
    run_until_ns(1000);
}

static void test_isr_that_never_clears_its_flag_is_reported_as_a_hang(void)
{
    CHECK_EQ(expect_fatal(storm), VMCU_EXIT_HANG);
    const vmcu_event_t *h = nth_event(VMCU_EV_HANG, 0);
    CHECK(h != NULL);
    CHECK(strcmp(h->name, "T3") == 0);
    CHECK_EQ(h->count, 10000);
}

static void unhandled(void)
{
    IEC0bits.IC1IE = 1; /* the tests define no _IC1Interrupt */
    IFS0bits.IC1IF = 1;
    Idle();
}

static void test_interrupt_without_isr_is_a_trap(void)
{
    CHECK_EQ(expect_fatal(unhandled), VMCU_EXIT_TRAP);
    const vmcu_event_t *t = nth_event(VMCU_EV_TRAP, 0);
    CHECK(t != NULL);
    CHECK(strcmp(t->name, "IC1") == 0);
}

static void test_deferred_store_in_one_expression_is_still_seen(void)
{
    PR2 = 500;
    T2CON = 0x8000;
    TMR2 = PR2; /* the TMR2 accessor may run before the PR2 one */
    CHECK_EQ(TMR2, 500);
    U1MODE = 0x8400;
    U1STA = 0x0400;
    U1BRG = 31;
    U1TXREG = U1BRG; /* a transmit write whose value needs another register */
    run_until_ns(200000);
    CHECK_EQ(count_events(VMCU_EV_UART_TX), 1);
    CHECK_EQ(nth_event(VMCU_EV_UART_TX, 0)->b, 31);
}

static void test_read_only_bits_ignore_writes(void)
{
    U1MODEbits.UARTEN = 1;
    U1STA = 0xFFFF; /* TRMT, UTXBF, URXDA, RIDLE are the hardware's; OERR can only be cleared */
    CHECK_EQ(U1STAbits.TRMT, 1);
    CHECK_EQ(U1STAbits.URXDA, 0);
    CHECK_EQ(U1STAbits.OERR, 0);
    CHECK_EQ(U1STAbits.UTXEN, 1);
}

/* A little scenario with UART echo, heartbeat edges and a PWM step. */
static void echo_isr(void)
{
    IFS0bits.U1RXIF = 0;
    while (U1STAbits.URXDA)
        U1TXREG = U1RXREG;
}

static void scenario(void)
{
    ADPCFG = 0xFFFF;
    TRISE = 0x0100;
    isr_body[V_U1RX] = echo_isr;
    U1BRG = 31;
    U1MODE = 0x8400;
    U1STA = 0x0400;
    IEC0bits.U1RXIE = 1;
    PTPER = 1023;
    PWMCON1 = 0x0011;
    PTCON = 0x8000;
    const uint8_t msg[5] = {'h', 'e', 'l', 'l', 'o'};
    vmcu_uart_send(vmcu_device.uart(1), at_ns(10000), msg, NULL, 5, PROTO_BAUD);
    vmcu_input_periodic(at_ns(0), vmcu_board_pin("heartbeat"), at_ns(1000000), at_ns(20000));
    vmcu_encoder_segment(vmcu_board_encoder[0], 0, 120, at_ns(1000000));
    for (unsigned ms = 1; ms <= 5; ms++) {
        PDC1 = (uint16_t)(200u * ms);
        LATEbits.LATE3 = ms & 1u;
        run_until_ns(ms * 1000000u);
    }
}

static vmcu_event_t first_run[256];
static size_t first_n;

static void test_same_inputs_give_the_same_outputs_at_the_same_times(void)
{
    scenario();
    size_t n;
    const vmcu_event_t *ev = vmcu_out_events(&n);
    CHECK(n > 10 && n <= 256);
    memcpy(first_run, ev, n * sizeof *ev);
    first_n = n;
    vmcu_reset();
    scenario();
    ev = vmcu_out_events(&n);
    CHECK_EQ(n, first_n);
    for (size_t i = 0; i < n; i++) {
        CHECK_EQ(ev[i].type, first_run[i].type);
        CHECK_EQ(ev[i].t, first_run[i].t);
        CHECK_EQ(ev[i].a, first_run[i].a);
        CHECK_EQ(ev[i].b, first_run[i].b);
        CHECK_EQ(ev[i].c, first_run[i].c);
    }
    CHECK_EQ(count_events(VMCU_EV_UART_TX), 5);
}

void test_irq_pins_register(void)
{
    vtest_add("a_division_by_zero_is_the_math_error_trap",
              test_a_division_by_zero_is_the_math_error_trap);
    vtest_add("int0_rising_and_int1_falling_edges_per_intxep",
              test_int0_rising_and_int1_falling_edges_per_intxep);
    vtest_add("cn_sets_cnif_on_any_change_of_an_enabled_digital_pin",
              test_cn_sets_cnif_on_any_change_of_an_enabled_digital_pin);
    vtest_add("higher_ipc_priority_runs_first_then_natural_order",
              test_higher_ipc_priority_runs_first_then_natural_order);
    vtest_add("cpu_ipl_masks_interrupts_at_or_below_it",
              test_cpu_ipl_masks_interrupts_at_or_below_it);
    vtest_add("priority_zero_disables_a_source", test_priority_zero_disables_a_source);
    vtest_add("hold_irq_defers_dispatch_to_the_end_of_the_window",
              test_hold_irq_defers_dispatch_to_the_end_of_the_window);
    vtest_add("isr_that_never_clears_its_flag_is_reported_as_a_hang",
              test_isr_that_never_clears_its_flag_is_reported_as_a_hang);
    vtest_add("interrupt_without_isr_is_a_trap", test_interrupt_without_isr_is_a_trap);
    vtest_add("deferred_store_in_one_expression_is_still_seen",
              test_deferred_store_in_one_expression_is_still_seen);
    vtest_add("read_only_bits_ignore_writes", test_read_only_bits_ignore_writes);
    vtest_add("same_inputs_give_the_same_outputs_at_the_same_times",
              test_same_inputs_give_the_same_outputs_at_the_same_times);
}
