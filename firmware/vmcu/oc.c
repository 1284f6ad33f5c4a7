/*
 * Output compare (FRM section 14): OCxR/OCxRS compared with TMR2 or TMR3 (OCTSEL).
 *
 * Compare modes (OCM 001..101) are one event per match, because every match changes the pin
 * or the flag: 001 starts low and goes high at OCxR, 010 starts high and goes low, 011
 * starts low and toggles at every OCxR match (OCxIF each time), 100 goes high at OCxR and low
 * at OCxRS once, 101 does so every timer period (OCxIF at the falling edge).
 *
 * PWM modes (110, and 111 whose fault input is not modelled) are computed, not stepped: the
 * pin rises at each period start and falls when TMRy reaches OCxR, and OCxRS is copied into
 * OCxR at the period boundary. A waveform that toggles every few cycles (the supervisor's
 * 7.3728 MHz clock for the motor controllers, PRy = 3) would otherwise be millions of events
 * per second, so the pin is reported once as "driven" (VMCU_OUT_DRIVEN), LOW at 0 % and
 * HIGH at 100 % duty, and each change of the waveform is one VMCU_EV_OC event with OCxR,
 * PRy and the period in cycles. The only scheduled event is a pending OCxRS reload. Pin
 * listeners do not see the individual edges of a running PWM (nothing on the dsPIC30F
 * routes an OC output to another peripheral's input).
 */
#include <stdio.h>

#include "periph.h"

#define OCM_MASK 0x0007u
#define OCTSEL 0x0008u

enum {
    OCM_OFF = 0,
    OCM_HIGH_ON_MATCH = 1,
    OCM_LOW_ON_MATCH = 2,
    OCM_TOGGLE = 3,
    OCM_PULSE = 4,
    OCM_PULSES = 5,
    OCM_PWM = 6,
    OCM_PWM_FAULT = 7
};

enum { STAGE_RISE = 0, STAGE_FALL = 1, STAGE_DONE = 2 };

static vmcu_timer_t *base(const vmcu_oc_t *oc)
{
    return (vmcu_reg_get(oc->con) & OCTSEL) ? oc->tmr3 : oc->tmr2;
}

static int is_pwm(unsigned mode)
{
    return mode >= OCM_PWM;
}

/* A waveform change of a PWM channel (or its leaving PWM mode): one VMCU_EV_OC. */
static void report_waveform(vmcu_oc_t *oc)
{
    vmcu_timer_t *t = base(oc);
    int pwm = is_pwm(oc->mode);
    int8_t s = pwm ? oc->state : -1;
    uint16_t r = pwm ? vmcu_reg_get(oc->r) : 0;
    uint16_t pr = pwm ? vmcu_reg_get(t->pr) : 0;
    uint32_t period = pwm ? ((uint32_t)pr + 1u) * t->ps : 0;
    if (s == oc->last.state && r == oc->last.r && pr == oc->last.pr && period == oc->last.period)
        return;
    if (!pwm && oc->last.state < 0)
        return; /* it never was a PWM */
    oc->last.state = s;
    oc->last.r = r;
    oc->last.pr = pr;
    oc->last.period = period;
    vmcu_event_t ev = {.type = VMCU_EV_OC, .a = (uint8_t)oc->unit,
                       .b = (uint8_t)(pwm ? s : (oc->mode == OCM_OFF ? VMCU_OUT_Z
                                                                     : oc->level)),
                       .c = r, .d = pr, .count = period, .t = vmcu_now, .name = oc->src.name};
    vmcu_out(&ev);
}

/* The next compare match of a compare mode at or after its current stage. */
static vmcu_time_t next_compare(const vmcu_oc_t *oc)
{
    if (oc->stage == STAGE_DONE)
        return VMCU_NEVER;
    uint16_t v = vmcu_reg_get(oc->stage == STAGE_FALL ? oc->rs : oc->r);
    return vmcu_timer_next_match(base(oc), v, vmcu_now);
}

/* Re-evaluate the pin and the next event after anything changed. */
static void update(vmcu_oc_t *oc)
{
    vmcu_timer_t *t = base(oc);
    int8_t s;
    vmcu_source_at(&oc->src, VMCU_NEVER);
    if (oc->mode == OCM_OFF) {
        s = -1; /* the port has the pin */
    } else if (is_pwm(oc->mode)) {
        uint16_t r = vmcu_reg_get(oc->r);
        uint32_t pr = vmcu_reg_get(t->pr);
        if (!t->running) {
            /* The time base stopped: the pin stays where the waveform left it. */
            if (oc->state == VMCU_OUT_DRIVEN)
                oc->level = vmcu_timer_value(t, vmcu_now) < r;
        } else if (r == 0) {
            oc->level = 0;
        } else if (r > pr) {
            oc->level = 1;
        }
        s = (t->running && r != 0 && r <= pr) ? VMCU_OUT_DRIVEN
                                              : (oc->level ? VMCU_OUT_HIGH : VMCU_OUT_LOW);
        if (t->running && vmcu_reg_get(oc->rs) != r)
            vmcu_source_at(&oc->src, vmcu_timer_next_match(t, 0, vmcu_now)); /* the reload */
    } else {
        s = oc->level ? VMCU_OUT_HIGH : VMCU_OUT_LOW;
        vmcu_source_at(&oc->src, next_compare(oc));
    }
    int changed = s != oc->state;
    oc->state = s;
    if (changed)
        vmcu_pins_update();
    report_waveform(oc);
}

static void fire(vmcu_source_t *src)
{
    vmcu_oc_t *oc = (vmcu_oc_t *)src;
    if (is_pwm(oc->mode)) {
        vmcu_reg_set(oc->r, vmcu_reg_get(oc->rs)); /* the period boundary: new duty */
        update(oc);
        return;
    }
    switch (oc->mode) {
    case OCM_HIGH_ON_MATCH:
    case OCM_LOW_ON_MATCH:
        oc->level = oc->mode == OCM_HIGH_ON_MATCH;
        oc->stage = STAGE_DONE;
        vmcu_irq_raise(oc->irq);
        break;
    case OCM_TOGGLE:
        oc->level ^= 1u;
        vmcu_irq_raise(oc->irq);
        break;
    case OCM_PULSE:
    case OCM_PULSES:
        if (oc->stage == STAGE_RISE) {
            oc->level = 1;
            oc->stage = STAGE_FALL;
        } else {
            oc->level = 0;
            oc->stage = oc->mode == OCM_PULSES ? STAGE_RISE : STAGE_DONE;
            vmcu_irq_raise(oc->irq);
        }
        break;
    default:
        break;
    }
    update(oc);
}

static void con_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    vmcu_oc_t *oc = ctx;
    unsigned mode = val & OCM_MASK;
    if (mode != (old & OCM_MASK)) {
        /* Entering a mode puts the pin at that mode's initial level. */
        oc->mode = (uint8_t)mode;
        oc->level = mode == OCM_LOW_ON_MATCH;
        oc->stage = STAGE_RISE;
        if (mode == OCM_PWM_FAULT && !oc->warned_fault) {
            fprintf(stderr, "vmcu: %s: OCM=111 runs as 110 (the fault input is not modelled)\n",
                    oc->src.name);
            oc->warned_fault = 1;
        }
    }
    update(oc);
}

static void r_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    (void)val;
    vmcu_oc_t *oc = ctx;
    if (is_pwm(oc->mode))
        vmcu_reg_set(oc->r, old); /* read-only in PWM mode: the hardware loads it */
    update(oc);
}

static void rs_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    (void)old;
    (void)val;
    update(ctx);
}

static void timer_changed(void *ctx)
{
    vmcu_oc_t *oc = ctx;
    if (oc->mode != OCM_OFF)
        update(oc);
}

static int pin_owner(void *ctx, vmcu_pin_t *pin)
{
    (void)pin;
    const vmcu_oc_t *oc = ctx;
    return oc->state; /* -1 while off: the port decides */
}

static void oc_reset(void *ctx)
{
    vmcu_oc_t *oc = ctx;
    oc->mode = OCM_OFF;
    oc->level = 0;
    oc->stage = STAGE_RISE;
    oc->state = -1;
    oc->last.state = -1;
    oc->last.r = oc->last.pr = 0;
    oc->last.period = 0;
    vmcu_source_at(&oc->src, VMCU_NEVER);
}

void vmcu_oc_attach(vmcu_oc_t *oc, int unit, uint16_t rs, uint16_t r, uint16_t con,
                    const char *irq, vmcu_pin_t *pin, vmcu_timer_t *tmr2, vmcu_timer_t *tmr3)
{
    static const char *const names[] = {"OC1", "OC2", "OC3", "OC4"};
    oc->src.name = names[(unit - 1) & 3];
    oc->src.fire = fire;
    oc->unit = unit;
    oc->rs = rs;
    oc->r = r;
    oc->con = con;
    oc->irq = vmcu_irq_find(irq);
    oc->tmr2 = tmr2;
    oc->tmr3 = tmr3;
    oc->pin = pin;
    vmcu_source_add(&oc->src);
    vmcu_reg_hooks_t hc = {.ctx = oc, .write = con_write};
    vmcu_reg_hooks_t hr = {.ctx = oc, .write = r_write};
    vmcu_reg_hooks_t hs = {.ctx = oc, .write = rs_write};
    vmcu_reg_hook(con, &hc);
    vmcu_reg_hook(r, &hr);
    vmcu_reg_hook(rs, &hs);
    vmcu_timer_listen(tmr2, timer_changed, oc);
    vmcu_timer_listen(tmr3, timer_changed, oc);
    if (pin != NULL) {
        pin->owner = pin_owner;
        pin->owner_ctx = oc;
    }
    vmcu_on_reset(oc_reset, oc);
}
