/*
 * Input capture (FRM section 13): on the selected edges of its pin the module copies TMR2 or
 * TMR3 into a 4-deep FIFO (ICxBUF reads pop it). ICBNE says the FIFO holds data; a capture
 * that finds it full sets ICOV and is lost, and nothing more is captured until the firmware
 * has read the FIFO empty, which also clears ICOV. ICI sets how many captures make one
 * interrupt; ICM=001 (every edge, "Hall sensor" mode) interrupts on every capture and never
 * overflows; ICM=111 only raises the interrupt on a rising edge.
 *
 * The pin is driven by the board's encoder, so the next capturing edge is computed from the
 * encoder segment rather than found by stepping the signal. Captures are computed lazily:
 * the scheduler hears only of the capture that will raise the interrupt; the ones before it
 * are made (each with the timer value of its own edge) when the firmware looks at ICxCON or
 * ICxBUF, when the module or the segment changes, or at that interrupt. Every look first
 * brings the module up to the current time, so the firmware sees what an event per edge
 * would have shown it.
 */
#include "periph.h"

#define ICM_MASK 0x0007u
#define ICBNE 0x0008u
#define ICOV 0x0010u
#define ICI_SHIFT 5
#define ICTMR 0x0080u

static unsigned icm(const vmcu_icap_t *ic)
{
    return vmcu_reg_get(ic->con) & ICM_MASK;
}

static int edge_kind(unsigned m)
{
    switch (m) {
    case 1:
        return VMCU_EDGE_ANY;
    case 2:
        return VMCU_EDGE_FALL;
    case 3:
    case 4:
    case 5:
    case 7:
        return VMCU_EDGE_RISE;
    default:
        return 0;
    }
}

static void show(vmcu_icap_t *ic)
{
    if (ic->n)
        vmcu_reg_set(ic->buf, ic->fifo[0]);
    else
        vmcu_reg_set(ic->buf, vmcu_reg_get(ic->buf)); /* drops a store the firmware made */
    uint16_t con = (uint16_t)(vmcu_reg_get(ic->con) & ~(ICBNE | ICOV));
    vmcu_reg_set(ic->con, (uint16_t)(con | (ic->n ? ICBNE : 0u) | (ic->blocked ? ICOV : 0u)));
}

static void capture(vmcu_icap_t *ic, vmcu_time_t at)
{
    unsigned m = icm(ic);
    if (vmcu_pin_is_analog(ic->pin))
        return;
    if (m == 7) {
        vmcu_irq_raise(ic->irq);
        return;
    }
    if (m == 4 || m == 5) {
        if (++ic->presc < (m == 4 ? 4 : 16))
            return;
        ic->presc = 0;
    }
    if (ic->blocked)
        return;
    if (ic->n == 4) {
        if (m != 1)
            ic->blocked = 1; /* the fifth capture is lost and sets ICOV */
        show(ic);
        return;
    }
    vmcu_timer_t *t = (vmcu_reg_get(ic->con) & ICTMR) ? ic->tmr2 : ic->tmr3;
    ic->fifo[ic->n++] = vmcu_timer_value(t, at);
    show(ic);
    unsigned every = m == 1 ? 1u : ((vmcu_reg_get(ic->con) >> ICI_SHIFT) & 3u) + 1u;
    if (++ic->ici_n >= every) {
        ic->ici_n = 0;
        vmcu_irq_raise(ic->irq);
    }
}

/* The next capturing edge after k_done (next_k, at src.next), recomputed whenever k_done,
 * ICM or the encoder segment changes; the catch-up keeps it up to date edge by edge. */
static void schedule_edge(vmcu_icap_t *ic)
{
    ic->edge_t = VMCU_NEVER;
    ic->next_k = UINT32_MAX;
    vmcu_encoder_t *enc = ic->pin->encoder;
    int kind = edge_kind(icm(ic));
    if (enc == NULL || kind == 0)
        return;
    uint32_t k = vmcu_encoder_next_edge(enc, ic->k_done, ic->pin->encoder_b, kind);
    ic->next_k = k;
    if (k == UINT32_MAX)
        return;
    ic->edge_t = vmcu_encoder_edge_time(enc, k);
    /* The classes of successive edges go round mod 4 and the pin's channel has two of them
     * (vmcu_encoder_next_edge): capturing edges are 2 apart if both capture, else 4. */
    const vmcu_enc_seg_t *c = &enc->cur;
    unsigned classes = 0;
    for (unsigned r = (unsigned)ic->pin->encoder_b; r < 4; r += 2) {
        int rising = c->dir > 0 ? (r < 2) : (r >= 2);
        if (kind & (rising ? VMCU_EDGE_RISE : VMCU_EDGE_FALL))
            classes++;
    }
    ic->step = classes == 2 ? 2u : 4u;
    ic->inc = c->dur < (1ull << 32) && c->n > 0;
    if (ic->inc) {
        uint64_t num = (uint64_t)k * c->dur + c->n - 1u;
        uint64_t d = (uint64_t)ic->step * c->dur;
        ic->q = num / c->n;
        ic->r = num % c->n;
        ic->dq = d / c->n;
        ic->dr = d % c->n;
    }
}

/* The capturing edge after next_k and its time, from next_k's. */
static void step_edge(vmcu_icap_t *ic, const vmcu_encoder_t *enc)
{
    uint64_t k = (uint64_t)ic->next_k + ic->step;
    if (k > enc->cur.n) {
        ic->next_k = UINT32_MAX;
        ic->edge_t = VMCU_NEVER;
        return;
    }
    ic->next_k = (uint32_t)k;
    if (ic->inc) {
        ic->q += ic->dq;
        ic->r += ic->dr;
        if (ic->r >= enc->cur.n) {
            ic->q++;
            ic->r -= enc->cur.n;
        }
        ic->edge_t = enc->cur.t0 + ic->q;
    } else {
        ic->edge_t = vmcu_encoder_edge_time(enc, (uint32_t)k);
    }
}

/* When the next interrupt comes, from the state after the edges so far: the capture that
 * completes ICI captures, if the FIFO has room for them (else the FIFO overflows first, or is
 * blocked: nothing interrupts until the firmware reads it). ICM=111 interrupts on every
 * rising edge; an analog pin is looked at edge by edge, as a capture checks it. */
static vmcu_time_t next_interrupt(const vmcu_icap_t *ic)
{
    if (ic->next_k == UINT32_MAX)
        return VMCU_NEVER;
    unsigned m = icm(ic);
    if (m == 7 || vmcu_pin_is_analog(ic->pin))
        return ic->edge_t;
    if (ic->blocked)
        return VMCU_NEVER;
    unsigned every = m == 1 ? 1u : ((vmcu_reg_get(ic->con) >> ICI_SHIFT) & 3u) + 1u;
    unsigned captures = every - ic->ici_n; /* ici_n < every between interrupts */
    if (ic->ici_n >= every || captures > 4u - ic->n)
        return VMCU_NEVER;
    uint64_t per = m == 4 ? 4u : m == 5 ? 16u : 1u;
    uint64_t edges = (per - ic->presc) + (uint64_t)(captures - 1u) * per;
    uint64_t k = (uint64_t)ic->next_k + (edges - 1u) * ic->step;
    const vmcu_encoder_t *enc = ic->pin->encoder;
    if (k > enc->cur.n)
        return VMCU_NEVER; /* beyond this segment: the next one schedules again */
    return edges == 1 ? ic->edge_t : vmcu_encoder_edge_time(enc, (uint32_t)k);
}

static void schedule_interrupt(vmcu_icap_t *ic)
{
    vmcu_source_at(&ic->src, next_interrupt(ic));
}

static void schedule(vmcu_icap_t *ic)
{
    schedule_edge(ic);
    schedule_interrupt(ic);
}

/* Look at the edges of the current segment up to now: every capturing edge from next_k on
 * whose time has come (edge k's time <= now exactly when k <= the edges done by now). */
static void catch_up(vmcu_icap_t *ic)
{
    vmcu_encoder_t *enc = ic->pin->encoder;
    if (enc == NULL)
        return;
    while (ic->next_k != UINT32_MAX && ic->edge_t <= vmcu_now) {
        capture(ic, ic->edge_t);
        step_edge(ic, enc);
    }
    /* Any k_done at or past the last edge looked at and before next_k names the same next
     * edge; past the end of the segment, none. */
    ic->k_done = ic->next_k != UINT32_MAX ? ic->next_k - 1u : enc->cur.n;
}

/* Catch up and tell the scheduler when the next interrupt is (refreshes, hooks, events). */
static void bring_up_to_date(vmcu_icap_t *ic)
{
    catch_up(ic);
    schedule_interrupt(ic);
}

static void fire(vmcu_source_t *s)
{
    bring_up_to_date((vmcu_icap_t *)s);
}

static void regs_refresh(void *ctx, uint16_t addr)
{
    (void)addr;
    vmcu_icap_t *ic = ctx;
    if (ic->edge_t <= vmcu_now)
        bring_up_to_date(ic);
}

static void segment_change(void *ctx, int before)
{
    vmcu_icap_t *ic = ctx;
    if (before) {
        catch_up(ic);
    } else {
        ic->k_done = 0; /* a new segment starts now: none of its edges is seen yet */
        schedule(ic);
    }
}

static void buf_pop(void *ctx, uint16_t addr)
{
    (void)addr;
    vmcu_icap_t *ic = ctx;
    catch_up(ic);
    if (ic->n == 0)
        return; /* reading an empty FIFO yields the last value again */
    for (unsigned i = 1; i < ic->n; i++)
        ic->fifo[i - 1] = ic->fifo[i];
    ic->n--;
    if (ic->n == 0)
        ic->blocked = 0;
    show(ic);
    schedule_interrupt(ic); /* room in the FIFO again */
}

static void clear_state(vmcu_icap_t *ic)
{
    ic->n = 0;
    ic->presc = 0;
    ic->ici_n = 0;
    ic->blocked = 0;
}

static void con_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    vmcu_icap_t *ic = ctx;
    catch_up(ic); /* the edges so far, under the settings before this write */
    if ((old & ICM_MASK) != (val & ICM_MASK)) {
        if ((val & ICM_MASK) == 0)
            clear_state(ic); /* turning the module off resets FIFO, flags and prescaler */
        if (ic->pin->encoder != NULL)
            ic->k_done = vmcu_encoder_done(ic->pin->encoder, vmcu_now);
    }
    show(ic);
    schedule(ic);
}

static void timer_changing(void *ctx)
{
    catch_up(ctx); /* the captures so far read the count as it was */
}

static void icap_reset(void *ctx)
{
    vmcu_icap_t *ic = ctx;
    clear_state(ic);
    ic->k_done = 0;
    ic->next_k = UINT32_MAX;
    ic->edge_t = VMCU_NEVER;
    vmcu_source_at(&ic->src, VMCU_NEVER);
}

void vmcu_icap_attach(vmcu_icap_t *ic, const char *name, uint16_t buf, uint16_t con,
                      const char *irq, vmcu_pin_t *pin, vmcu_timer_t *tmr2, vmcu_timer_t *tmr3)
{
    ic->src.name = name;
    ic->src.fire = fire;
    ic->src.local = 1; /* captures touch only ICxBUF, ICxCON and ICxIF */
    ic->buf = buf;
    ic->con = con;
    ic->irq = vmcu_irq_find(irq);
    ic->pin = pin;
    ic->tmr2 = tmr2;
    ic->tmr3 = tmr3;
    vmcu_source_add(&ic->src);
    vmcu_reg_hooks_t hb = {.ctx = ic, .refresh = regs_refresh, .pop = buf_pop};
    vmcu_reg_hooks_t hc = {.ctx = ic, .refresh = regs_refresh, .write = con_write};
    vmcu_reg_hook(buf, &hb);
    vmcu_reg_hook(con, &hc);
    vmcu_on_reset(icap_reset, ic);
    if (tmr2 != NULL)
        vmcu_timer_listen_before(tmr2, timer_changing, ic);
    if (tmr3 != NULL)
        vmcu_timer_listen_before(tmr3, timer_changing, ic);
}

void vmcu_icap_wired(vmcu_icap_t *ic)
{
    if (ic->pin->encoder != NULL)
        vmcu_encoder_listen(ic->pin->encoder, segment_change, ic);
}
