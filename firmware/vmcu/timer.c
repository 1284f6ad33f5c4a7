/*
 * General-purpose timers (TMR1..TMR3, FRM section 12). TMRx is never stepped: its value at
 * any instant follows from the time base, the prescaler and PRx. A period match (TMRx reaches
 * PRx and resets to 0 on the next count, TxIF set) is an event only while TxIF is clear,
 * because a match that finds the flag already set changes nothing the firmware can see.
 *
 * Not modelled: external clock (TCS=1) and gated mode (TGATE=1) count nothing (no TxCK
 * signal is wired), and 32-bit mode (T32=1) counts as two 16-bit timers.
 */
#include <stdio.h>

#include "periph.h"

#define TON 0x8000u
#define TGATE 0x0040u
#define TCKPS_SHIFT 4
#define T32 0x0008u
#define TCS 0x0002u

static const uint32_t prescale[4] = {1, 8, 64, 256};

static uint64_t ticks(const vmcu_timer_t *t, vmcu_time_t at)
{
    if (!t->running || at <= t->t_base)
        return 0;
    /* The prescalers are powers of two: shift rather than divide (this is on every capture). */
    return (at - t->t_base) >> (unsigned)__builtin_ctz(t->ps);
}

uint16_t vmcu_timer_value(const vmcu_timer_t *t, vmcu_time_t at)
{
    uint64_t j = ticks(t, at);
    uint32_t pr = vmcu_reg_get(t->pr);
    uint32_t v0 = t->tmr_base;
    if (j == 0)
        return (uint16_t)v0;
    if (pr == 0)
        return 0;
    uint64_t period = (uint64_t)pr + 1;
    if (pr == 0xFFFFu)
        return (uint16_t)(v0 + j); /* free-running: the 16-bit wrap is the period */
    if (v0 <= pr)
        return (uint16_t)((v0 + j) % period);
    uint64_t to_wrap = 0x10000u - v0; /* above PRx: counts up to 0xFFFF first, no match */
    if (j < to_wrap)
        return (uint16_t)(v0 + j);
    return (uint16_t)((j - to_wrap) % period);
}

vmcu_time_t vmcu_timer_next_match(const vmcu_timer_t *t, uint16_t v, vmcu_time_t after)
{
    if (!t->running)
        return VMCU_NEVER;
    uint32_t pr = vmcu_reg_get(t->pr);
    uint64_t j0 = ticks(t, after); /* ticks done by `after`: a match is a later tick */
    uint64_t j = UINT64_MAX;
    uint32_t v0 = t->tmr_base;
    if (pr == 0) {
        if (v == 0)
            j = j0 + 1; /* every tick resets the count to 0 */
    } else if (pr == 0xFFFFu || v0 <= pr) {
        uint64_t period = (uint64_t)pr + 1;
        if (v <= pr) {
            /* value(j) = (v0 + j) mod period: j = r, r + period, ... with r in 1..period */
            uint64_t r = ((uint64_t)v + period - v0) % period;
            if (r == 0)
                r = period;
            j = r > j0 ? r : r + ((j0 - r) / period + 1) * period;
        }
    } else {
        /* Above PRx the count runs up to 0xFFFF first, then wraps into the period. */
        uint64_t to_wrap = 0x10000u - v0, period = (uint64_t)pr + 1;
        if (v > v0 && v - v0 > j0)
            j = v - v0;
        else if (v <= pr) {
            uint64_t r = to_wrap + v; /* value(to_wrap) = 0 */
            j = r > j0 ? r : r + ((j0 - r) / period + 1) * period;
        }
    }
    if (j == UINT64_MAX)
        return VMCU_NEVER;
    return t->t_base + j * t->ps;
}

void vmcu_timer_listen(vmcu_timer_t *t, void (*fn)(void *ctx), void *ctx)
{
    if (t->nlisten < VMCU_TIMER_LISTENERS) {
        t->listen[t->nlisten] = fn;
        t->listen_ctx[t->nlisten] = ctx;
        t->nlisten++;
    }
}

void vmcu_timer_listen_before(vmcu_timer_t *t, void (*fn)(void *ctx), void *ctx)
{
    if (t->nbefore < VMCU_TIMER_CAPTURES) {
        t->before[t->nbefore] = fn;
        t->before_ctx[t->nbefore] = ctx;
        t->nbefore++;
    }
}

static void changing(vmcu_timer_t *t)
{
    for (unsigned k = 0; k < t->nbefore; k++)
        t->before[k](t->before_ctx[k]);
}

static void changed(vmcu_timer_t *t)
{
    for (unsigned k = 0; k < t->nlisten; k++)
        t->listen[k](t->listen_ctx[k]);
}

/* Move the time base to the last tick so that PRx/prescaler changes keep the count. */
static void rebase(vmcu_timer_t *t)
{
    uint64_t j = ticks(t, vmcu_now);
    t->tmr_base = vmcu_timer_value(t, vmcu_now);
    t->t_base += j * t->ps;
}

static void schedule(vmcu_timer_t *t)
{
    vmcu_source_at(&t->src, VMCU_NEVER);
    uint32_t pr = vmcu_reg_get(t->pr);
    if (!t->running || pr == 0 || vmcu_irq_flag(t->irq))
        return;
    uint64_t period = (uint64_t)pr + 1;
    uint64_t first = t->tmr_base <= pr ? period - t->tmr_base
                                       : (0x10000u - t->tmr_base) + period;
    uint64_t jn = ticks(t, vmcu_now);
    uint64_t r = jn < first ? first : first + ((jn - first) / period + 1) * period;
    vmcu_source_at(&t->src, t->t_base + r * t->ps);
}

static void fire(vmcu_source_t *s)
{
    vmcu_timer_t *t = (vmcu_timer_t *)s;
    vmcu_irq_raise(t->irq);
    schedule(t);
}

static void flag_cleared(void *ctx)
{
    schedule(ctx);
}

static void tmr_refresh(void *ctx, uint16_t addr)
{
    vmcu_timer_t *t = ctx;
    vmcu_reg_set(addr, vmcu_timer_value(t, vmcu_now));
}

static void tmr_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    (void)old;
    vmcu_timer_t *t = ctx;
    changing(t);
    t->tmr_base = val; /* a write also clears the prescaler */
    t->t_base = vmcu_now;
    schedule(t);
    changed(t);
}

static void pr_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    (void)val;
    vmcu_timer_t *t = ctx;
    changing(t);
    /* Count up to now with the old period, then go on with the new one. */
    vmcu_reg_set(t->pr, old);
    rebase(t);
    vmcu_reg_set(t->pr, val);
    schedule(t);
    changed(t);
}

static void con_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    vmcu_timer_t *t = ctx;
    changing(t);
    if (t->running)
        rebase(t);
    int run = (val & TON) && !(val & TCS) && !(val & TGATE);
    if (run && !t->running)
        t->t_base = vmcu_now; /* the prescaler starts from zero */
    t->running = run;
    t->ps = prescale[(val >> TCKPS_SHIFT) & 3u];
    if ((val & T32) && !(old & T32) && !t->warned_t32) {
        fprintf(stderr, "vmcu: %s: T32=1 (32-bit timer) is not modelled\n", t->src.name);
        t->warned_t32 = 1;
    }
    schedule(t);
    changed(t);
}

static void timer_reset(void *ctx)
{
    vmcu_timer_t *t = ctx;
    t->running = 0;
    t->ps = 1;
    t->t_base = 0;
    t->tmr_base = 0;
    vmcu_source_at(&t->src, VMCU_NEVER);
}

void vmcu_timer_attach(vmcu_timer_t *t, const char *name, uint16_t tmr, uint16_t pr,
                       uint16_t con, const char *irq)
{
    t->src.name = name;
    t->src.fire = fire;
    t->tmr = tmr;
    t->pr = pr;
    t->con = con;
    t->irq = vmcu_irq_find(irq);
    vmcu_source_add(&t->src);
    vmcu_reg_hooks_t ht = {.ctx = t, .refresh = tmr_refresh, .write = tmr_write};
    vmcu_reg_hooks_t hp = {.ctx = t, .write = pr_write};
    vmcu_reg_hooks_t hc = {.ctx = t, .write = con_write};
    vmcu_reg_hook(tmr, &ht);
    vmcu_reg_hook(pr, &hp);
    vmcu_reg_hook(con, &hc);
    vmcu_irq_on_clear(t->irq, flag_cleared, t);
    vmcu_on_reset(timer_reset, t);
}
