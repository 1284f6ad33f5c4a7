/*
 * A tiny test framework for the vmcu's C tests, and the helpers every test uses: reset the
 * virtual MCU, run virtual time, look at the output log, install ISR bodies.
 *
 * The tests are firmware too: they configure peripherals through the XC16 register names,
 * sleep in Idle() and let their ISRs (test_isrs.c) run, then check what the models did.
 */
#ifndef VTEST_H
#define VTEST_H

#include <stdint.h>
#include <stdio.h>

#include "vmcu.h"

/* Record a failed check and leave the test. */
#define CHECK(cond)                                                                 \
    do {                                                                            \
        if (!(cond)) {                                                              \
            vtest_fail(__FILE__, __LINE__, #cond, 0, 0, 0);                         \
            return;                                                                 \
        }                                                                           \
    } while (0)
#define CHECK_EQ(a, b)                                                              \
    do {                                                                            \
        long long va_ = (long long)(a), vb_ = (long long)(b);                       \
        if (va_ != vb_) {                                                           \
            vtest_fail(__FILE__, __LINE__, #a " == " #b, 1, va_, vb_);              \
            return;                                                                 \
        }                                                                           \
    } while (0)

void vtest_fail(const char *file, int line, const char *what, int with_values, long long a,
                long long b);

/* Build the device and board with the test driver (Idle() returns at the horizon). */
void vtest_init(void);
/* Add a test to the list. */
void vtest_add(const char *name, void (*fn)(void));
/* Run every test from power-on reset (before_each after the reset), print the results;
 * returns the exit status. */
int vtest_run(const char *program, void (*before_each)(void));

/* Run virtual time up to ns (all events at or before it), sleeping in Idle(). */
void run_until_ns(uint64_t ns);
/* ns -> cycles, as inputs are timed. */
vmcu_time_t at_ns(uint64_t ns);
/* The n-th logged output of type `type` (0-based), or NULL. */
const vmcu_event_t *nth_event(int type, size_t n);
/* How many outputs of type `type` are logged. */
size_t count_events(int type);

/* ISR bodies the 30F4012 tests install (NULL: the ISR just clears its flag). */
enum { V_INT0, V_INT1, V_INT2, V_T1, V_T2, V_T3, V_IC2, V_U1RX, V_U1TX, V_ADC, V_CN, V_QEI,
       V_PWM, V_MATH, V_COUNT };
extern void (*isr_body[V_COUNT])(void);
/* Order in which ISRs ran since the reset (vector ids), for priority tests. */
extern int isr_order[64];
extern unsigned isr_count;

/* Set by a test that expects vmcu_fatal() (a hang or trap): the code it was called with. */
extern int fatal_code;
/* Run fn; if it ends in vmcu_fatal(), return the exit code (else 0). */
int expect_fatal(void (*fn)(void));

#endif /* VTEST_H */
