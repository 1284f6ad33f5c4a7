/*
 * Motor-control PWM (FRM section 15): the PTMR time base (free-running, single-event, or
 * up/down counting), PTPER and PDCx buffered and taken over at the period boundary (at the
 * half period too in the double-update mode) unless PWMCON2.UDIS holds them, the PTOPS
 * postscaled PWMIF, PENxH/PENxL pin ownership and OVDCON overrides.
 *
 * The outputs are not toggled edge by edge: the model reports each change of a channel's
 * effective duty (PDC, in TCY/2 units, against PTPER) as a PWM event at the instant it takes
 * effect, which is what a plant driven by the H-bridge needs. Dead time (DTCON1) and the
 * fault input (FLTACON) are stored, not modelled.
 */
#include "periph.h"

#define PTEN 0x8000u
#define PTOPS_SHIFT 4
#define PTCKPS_SHIFT 2
#define UDIS 0x0001u
#define PTDIR 0x8000u

enum { R_PTCON, R_PTMR, R_PTPER, R_SEVTCMP, R_PWMCON1, R_PWMCON2, R_DTCON1, R_FLTACON, R_OVDCON };

static const uint32_t prescale[4] = {1, 4, 16, 64};

static unsigned ptmod(const vmcu_mcpwm_t *p)
{
    return vmcu_reg_get(p->ptcon) & 3u;
}

/* Period length in cycles (up/down modes count up and down). */
static uint64_t period(const vmcu_mcpwm_t *p)
{
    uint64_t n = (uint64_t)(p->ptper_eff & 0x7FFFu) + 1u;
    return (ptmod(p) >= 2 ? 2 * n : n) * p->ps;
}

static uint8_t flags_of(const vmcu_mcpwm_t *p, unsigned c)
{
    uint16_t con1 = vmcu_reg_get(p->pwmcon1), ovd = vmcu_reg_get(p->ovdcon);
    uint8_t f = 0;
    if (p->running)
        f |= VMCU_PWMF_PTEN;
    if (con1 & (0x10u << c))
        f |= VMCU_PWMF_PENH;
    if (con1 & (0x01u << c))
        f |= VMCU_PWMF_PENL;
    if (!(ovd & (0x0200u << (2 * c))))
        f |= VMCU_PWMF_OVRH;
    if (!(ovd & (0x0100u << (2 * c))))
        f |= VMCU_PWMF_OVRL;
    if (ptmod(p) >= 2)
        f |= VMCU_PWMF_UPDOWN;
    return f;
}

static void report(vmcu_mcpwm_t *p)
{
    for (unsigned c = 0; c < VMCU_PWM_CH; c++) {
        uint8_t f = flags_of(p, c);
        uint16_t pdc = p->pdc_eff[c], per = p->ptper_eff;
        int used = (f | p->last[c].flags) & (VMCU_PWMF_PENH | VMCU_PWMF_PENL);
        if (!used || (pdc == p->last[c].pdc && per == p->last[c].ptper && f == p->last[c].flags))
            continue;
        p->last[c].pdc = pdc;
        p->last[c].ptper = per;
        p->last[c].flags = f;
        vmcu_event_t ev = {.type = VMCU_EV_PWM, .a = (uint8_t)(c + 1), .b = f, .c = pdc,
                           .d = per, .t = vmcu_now};
        vmcu_out(&ev);
    }
    vmcu_pins_update();
}

static void take_buffers(vmcu_mcpwm_t *p)
{
    for (unsigned c = 0; c < VMCU_PWM_CH; c++)
        p->pdc_eff[c] = vmcu_reg_get(p->pdc[c]);
    p->ptper_eff = vmcu_reg_get(p->ptper);
    p->update_pending = 0;
}

/* The next period start after now (the next half period in double-update mode). */
static vmcu_time_t next_boundary(const vmcu_mcpwm_t *p, int halves)
{
    uint64_t per = period(p);
    if (halves)
        per /= 2;
    if (per == 0)
        per = 1;
    uint64_t m = (vmcu_now - p->t_base) / per;
    return p->t_base + (m + 1) * per;
}

static void schedule(vmcu_mcpwm_t *p)
{
    vmcu_source_at(&p->src, VMCU_NEVER);
    if (!p->running)
        return;
    int want_if = !vmcu_irq_flag(p->irq);
    int want_update = p->update_pending && !(vmcu_reg_get(p->pwmcon2) & UDIS);
    if (want_if || want_update || ptmod(p) == 1)
        vmcu_source_at(&p->src, next_boundary(p, ptmod(p) == 3 && want_update && !want_if));
}

static void fire(vmcu_source_t *s)
{
    vmcu_mcpwm_t *p = (vmcu_mcpwm_t *)s;
    uint64_t per = period(p);
    int full = per && (vmcu_now - p->t_base) % per == 0;
    if (p->update_pending && !(vmcu_reg_get(p->pwmcon2) & UDIS)) {
        take_buffers(p);
        report(p);
    }
    if (full) {
        unsigned post = ((vmcu_reg_get(p->ptcon) >> PTOPS_SHIFT) & 15u) + 1u;
        if (++p->periods >= post) {
            p->periods = 0;
            vmcu_irq_raise(p->irq);
        }
        if (ptmod(p) == 1) { /* single event: the time base stops after one period */
            p->running = 0;
            vmcu_reg_bits(p->ptcon, PTEN, 0);
            report(p);
        }
    }
    schedule(p);
}

static void ptmr_refresh(void *ctx, uint16_t addr)
{
    vmcu_mcpwm_t *p = ctx;
    (void)addr;
    if (!p->running)
        return;
    uint64_t n = (uint64_t)(p->ptper_eff & 0x7FFFu) + 1u;
    uint64_t j = ((vmcu_now - p->t_base) / p->ps) % (ptmod(p) >= 2 ? 2 * n : n);
    uint16_t v = (uint16_t)(j < n ? j : 2 * n - j);
    if (ptmod(p) >= 2 && j >= n)
        v |= PTDIR;
    vmcu_reg_set(p->ptmr, v);
}

static void ptmr_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    vmcu_mcpwm_t *p = ctx;
    (void)addr;
    (void)old;
    p->t_base = vmcu_now - (uint64_t)(val & 0x7FFFu) * p->ps;
    schedule(p);
}

static void ptcon_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    vmcu_mcpwm_t *p = ctx;
    (void)addr;
    (void)old;
    int run = (val & PTEN) != 0;
    p->ps = prescale[(val >> PTCKPS_SHIFT) & 3u];
    if (run && !p->running) {
        p->t_base = vmcu_now;
        p->periods = 0;
        take_buffers(p);
    }
    p->running = run;
    report(p);
    schedule(p);
}

static void buffered_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    vmcu_mcpwm_t *p = ctx;
    (void)addr;
    (void)old;
    (void)val;
    if (p->running) {
        p->update_pending = 1;
    } else {
        take_buffers(p); /* no time base running: nothing to wait for */
        report(p);
    }
    schedule(p);
}

static void config_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    vmcu_mcpwm_t *p = ctx;
    (void)addr;
    (void)old;
    (void)val;
    report(p);
    schedule(p);
}

static void flag_cleared(void *ctx)
{
    schedule(ctx);
}

/* A PWM pin enabled by PENxH/L is the module's output, whatever the port says. */
static int pin_owner(void *ctx, vmcu_pin_t *pin)
{
    vmcu_mcpwm_t *p = ctx;
    uint16_t con1 = vmcu_reg_get(p->pwmcon1);
    for (unsigned c = 0; c < VMCU_PWM_CH; c++) {
        if (pin == p->pin_h[c] && (con1 & (0x10u << c)))
            return p->running ? VMCU_OUT_DRIVEN : VMCU_OUT_LOW;
        if (pin == p->pin_l[c] && (con1 & (0x01u << c)))
            return p->running ? VMCU_OUT_DRIVEN : VMCU_OUT_LOW;
    }
    return -1;
}

static void pwm_reset(void *ctx)
{
    vmcu_mcpwm_t *p = ctx;
    p->running = 0;
    p->ps = 1;
    p->t_base = 0;
    p->periods = 0;
    take_buffers(p);
    for (unsigned c = 0; c < VMCU_PWM_CH; c++) {
        p->last[c].pdc = p->pdc_eff[c];
        p->last[c].ptper = p->ptper_eff;
        p->last[c].flags = flags_of(p, c);
    }
    vmcu_source_at(&p->src, VMCU_NEVER);
}

void vmcu_mcpwm_attach(vmcu_mcpwm_t *p, const uint16_t regs[9], const uint16_t pdc[3],
                       const char *irq, vmcu_pin_t *const pin_h[3], vmcu_pin_t *const pin_l[3])
{
    p->src.name = "PWM";
    p->src.fire = fire;
    p->ptcon = regs[R_PTCON];
    p->ptmr = regs[R_PTMR];
    p->ptper = regs[R_PTPER];
    p->sevtcmp = regs[R_SEVTCMP];
    p->pwmcon1 = regs[R_PWMCON1];
    p->pwmcon2 = regs[R_PWMCON2];
    p->dtcon1 = regs[R_DTCON1];
    p->fltacon = regs[R_FLTACON];
    p->ovdcon = regs[R_OVDCON];
    p->irq = vmcu_irq_find(irq);
    vmcu_source_add(&p->src);
    vmcu_reg_hooks_t hcon = {.ctx = p, .write = ptcon_write};
    vmcu_reg_hooks_t htmr = {.ctx = p, .refresh = ptmr_refresh, .write = ptmr_write};
    vmcu_reg_hooks_t hbuf = {.ctx = p, .write = buffered_write};
    vmcu_reg_hooks_t hcfg = {.ctx = p, .write = config_write};
    vmcu_reg_hook(p->ptcon, &hcon);
    vmcu_reg_hook(p->ptmr, &htmr);
    vmcu_reg_hook(p->ptper, &hbuf);
    vmcu_reg_hook(p->pwmcon1, &hcfg);
    vmcu_reg_hook(p->pwmcon2, &hcfg);
    vmcu_reg_hook(p->ovdcon, &hcfg);
    for (unsigned c = 0; c < VMCU_PWM_CH; c++) {
        p->pdc[c] = pdc[c];
        vmcu_reg_hook(pdc[c], &hbuf);
        p->pin_h[c] = pin_h[c];
        p->pin_l[c] = pin_l[c];
        if (pin_h[c] != NULL) {
            pin_h[c]->owner = pin_owner;
            pin_h[c]->owner_ctx = p;
        }
        if (pin_l[c] != NULL) {
            pin_l[c]->owner = pin_owner;
            pin_l[c]->owner_ctx = p;
        }
    }
    vmcu_irq_on_clear(p->irq, flag_cleared, p);
    vmcu_on_reset(pwm_reset, p);
}
