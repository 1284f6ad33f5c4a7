/*
 * Quadrature encoder interface (FRM section 16). POSCNT follows the encoder's phase lazily:
 * x4 counts every edge of A and B, x2 every edge of A (of B with SWPAB); A leading B counts
 * up (down with SWPAB). In the MAXCNT modes the counter runs 0..MAXCNT, wrapping to 0 upwards
 * and to MAXCNT downwards, and each wrap sets QEIIF; in the index modes it wraps at 16 bits
 * (no index pulse is wired). UPDN shows the direction of the last count.
 *
 * Not modelled: the 16-bit timer mode (QEIM=001), the digital filter (DFLTCON is stored), the
 * index input, CNTERR (the board's encoder never skips a state).
 */
#include <stdio.h>

#include "periph.h"

#define QEIM_SHIFT 8
#define UPDN 0x0800u
#define SWPAB 0x0080u

static unsigned mode(const vmcu_qei_t *q)
{
    return (vmcu_reg_get(q->con) >> QEIM_SHIFT) & 7u;
}

static int64_t floor_div2(int64_t v)
{
    return v >= 0 ? v / 2 : -((-v + 1) / 2);
}

/* Counts between encoder phases p0 and p1 in the current mode. */
static int64_t counts(const vmcu_qei_t *q, int64_t p0, int64_t p1)
{
    int swap = (vmcu_reg_get(q->con) & SWPAB) != 0;
    unsigned m = mode(q);
    if (m == 6 || m == 7)
        return swap ? p0 - p1 : p1 - p0;
    /* x2: edges of A are the transitions from an even phase; of B from an odd one. */
    if (swap)
        return -(floor_div2(p1) - floor_div2(p0));
    return floor_div2(p1 + 1) - floor_div2(p0 + 1);
}

static int inputs_digital(const vmcu_qei_t *q)
{
    return !vmcu_pin_is_analog(q->qea) && !vmcu_pin_is_analog(q->qeb);
}

static void advance(vmcu_qei_t *q)
{
    if (q->enc == NULL || q->advanced_at == vmcu_now)
        return; /* the same instant: nothing can have moved */
    q->advanced_at = vmcu_now;
    int64_t ph = vmcu_encoder_phase(q->enc, vmcu_now);
    int64_t p0 = q->ph_base;
    q->ph_base = ph;
    unsigned m = mode(q);
    if (ph == p0 || m < 4 || !inputs_digital(q))
        return;
    int64_t c = counts(q, p0, ph);
    if (c == 0)
        return;
    int64_t pos = vmcu_reg_get(q->pos) + c;
    if (m == 7 || m == 5) {
        int64_t span = (int64_t)vmcu_reg_get(q->max) + 1;
        if (pos < 0 || pos >= span) { /* in range, the remainder is pos itself */
            vmcu_irq_raise(q->irq);
            pos %= span;
            if (pos < 0)
                pos += span;
        }
    } else {
        pos &= 0xFFFF;
    }
    vmcu_reg_set(q->pos, (uint16_t)pos);
    vmcu_reg_bits(q->con, UPDN, c > 0);
}

static void schedule(vmcu_qei_t *q)
{
    vmcu_source_at(&q->src, VMCU_NEVER);
    unsigned m = mode(q);
    vmcu_encoder_t *enc = q->enc;
    if (enc == NULL || (m != 7 && m != 5) || vmcu_irq_flag(q->irq) || enc->cur.n == 0 ||
        !inputs_digital(q))
        return;
    int swap = (vmcu_reg_get(q->con) & SWPAB) != 0;
    int up = (enc->cur.dir > 0) != swap;
    uint32_t pos = vmcu_reg_get(q->pos), max = vmcu_reg_get(q->max);
    uint64_t need = up ? (pos <= max ? (uint64_t)max - pos + 1 : 1) : (uint64_t)pos + 1;
    uint32_t k0 = vmcu_encoder_done(enc, vmcu_now);
    uint64_t k;
    if (m == 7) {
        k = k0 + need;
    } else {
        uint32_t first = k0 + 1;
        if ((int)(vmcu_encoder_edge_class(enc, first) & 1u) != swap)
            first++;
        k = first + 2 * (need - 1);
    }
    if (k <= enc->cur.n)
        vmcu_source_at(&q->src, vmcu_encoder_edge_time(enc, (uint32_t)k));
}

static void fire(vmcu_source_t *s)
{
    vmcu_qei_t *q = (vmcu_qei_t *)s;
    q->advanced_at = VMCU_NEVER;
    advance(q);
    schedule(q);
}

static void segment_change(void *ctx, int before)
{
    vmcu_qei_t *q = ctx;
    if (before) {
        q->advanced_at = VMCU_NEVER; /* edges at this instant may not be counted yet */
        advance(q);
    }
    else
        schedule(q);
}

static void refresh(void *ctx, uint16_t addr)
{
    (void)addr;
    advance(ctx);
}

static void pos_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    (void)old;
    (void)val;
    vmcu_qei_t *q = ctx;
    if (q->enc != NULL)
        q->ph_base = vmcu_encoder_phase(q->enc, vmcu_now);
    q->advanced_at = vmcu_now;
    schedule(q);
}

static void con_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    vmcu_qei_t *q = ctx;
    if (q->enc != NULL)
        q->ph_base = vmcu_encoder_phase(q->enc, vmcu_now);
    q->advanced_at = vmcu_now;
    if (((val >> QEIM_SHIFT) & 7u) == 1 && ((old >> QEIM_SHIFT) & 7u) != 1 && !q->warned_timer) {
        fprintf(stderr, "vmcu: QEI timer mode (QEIM=001) is not modelled\n");
        q->warned_timer = 1;
    }
    schedule(q);
}

static void max_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    (void)old;
    (void)val;
    schedule(ctx);
}

static void flag_cleared(void *ctx)
{
    schedule(ctx);
}

static void qei_reset(void *ctx)
{
    vmcu_qei_t *q = ctx;
    q->ph_base = 0;
    q->advanced_at = VMCU_NEVER;
    vmcu_source_at(&q->src, VMCU_NEVER);
}

void vmcu_qei_attach(vmcu_qei_t *q, uint16_t con, uint16_t dflt, uint16_t pos, uint16_t max,
                     const char *irq, vmcu_pin_t *qea, vmcu_pin_t *qeb)
{
    q->src.name = "QEI";
    q->src.fire = fire;
    q->con = con;
    q->dflt = dflt;
    q->pos = pos;
    q->max = max;
    q->irq = vmcu_irq_find(irq);
    q->qea = qea;
    q->qeb = qeb;
    vmcu_source_add(&q->src);
    vmcu_reg_hooks_t hpos = {.ctx = q, .refresh = refresh, .write = pos_write};
    vmcu_reg_hooks_t hcon = {.ctx = q, .refresh = refresh, .write = con_write};
    vmcu_reg_hooks_t hmax = {.ctx = q, .write = max_write};
    vmcu_reg_hook(pos, &hpos);
    vmcu_reg_hook(con, &hcon);
    vmcu_reg_hook(max, &hmax);
    vmcu_irq_on_clear(q->irq, flag_cleared, q);
    vmcu_on_reset(qei_reset, q);
}

void vmcu_qei_wired(vmcu_qei_t *q)
{
    q->enc = q->qea->encoder;
    if (q->enc != NULL)
        vmcu_encoder_listen(q->enc, segment_change, q);
}
