/*
 * The 10-bit high-speed A/D converter of the dsPIC30F motor-control parts (FRM section 17),
 * channel 0 only (CHPS=00).
 *
 * Timing: TAD = TCY * (ADCS + 1) / 2 (or about 1.2 us with ADRC=1); sampling lasts SAMC TAD in
 * auto-convert mode; a conversion takes 12 TAD; the input is sampled when sampling ends.
 * Each result goes to ADCBUF[i] (i counts the conversions of the SMPI+1 sequence; with BUFM=1
 * the two halves alternate and BUFS tells which one is filling); ADIF is set after SMPI+1
 * conversions. The input is CH0SA (CH0SB on odd samples with ALTS; the ADCSSL channels in
 * turn with CSCNA) against VREF- or AN1 (CH0NA), the reference per VCFG, the result
 * formatted per FORM.
 *
 * Continuous mode (ASAM=1, SSRC=111, the dsPID's) is computed, not stepped: results are
 * written when the firmware looks or when an input changes, and only the interrupting
 * conversion is an event (and only while ADIF is clear). Manual sampling (ASAM=0, SAMP set by
 * software; SSRC=000 or 111) is stepped. Other trigger sources (INT0, TMR3, PWM) are not
 * modelled.
 */
#include <stdio.h>

#include "periph.h"

#define ADON 0x8000u
#define SSRC_SHIFT 5
#define FORM_SHIFT 8
#define ASAM 0x0004u
#define SAMP 0x0002u
#define DONE 0x0001u
#define ALTS 0x0001u
#define BUFM 0x0002u
#define SMPI_SHIFT 2
#define BUFS 0x0080u
#define CSCNA 0x0400u
#define VCFG_SHIFT 13
#define ADRC 0x0080u
#define ADRC_TAD_NS 1200u

static vmcu_adc_t *the_adc; /* for the analog-input hook */

static unsigned smpi1(const vmcu_adc_t *a)
{
    return ((vmcu_reg_get(a->con2) >> SMPI_SHIFT) & 15u) + 1u;
}

/* TAD in half instruction cycles. */
static uint64_t tad2(const vmcu_adc_t *a)
{
    uint16_t c3 = vmcu_reg_get(a->con3);
    if (c3 & ADRC) {
        uint64_t t = vmcu_ns_to_cycles(ADRC_TAD_NS) * 2;
        return t ? t : 1;
    }
    return (uint64_t)(c3 & 0x3Fu) + 1u;
}

static uint64_t samc(const vmcu_adc_t *a)
{
    uint64_t s = (vmcu_reg_get(a->con3) >> 8) & 31u;
    return s ? s : 1; /* SAMC=0 is not allowed in auto-convert; treat as 1 TAD */
}

/* Channel converted at position i of the sequence. */
static int channel(const vmcu_adc_t *a, unsigned i, int *neg)
{
    uint16_t c2 = vmcu_reg_get(a->con2), chs = vmcu_reg_get(a->chs);
    int mux_b = (c2 & ALTS) && (i & 1u);
    *neg = mux_b ? (chs >> 12) & 1 : (chs >> 4) & 1;
    if (mux_b)
        return (chs >> 8) & 15;
    if (c2 & CSCNA) {
        uint16_t sel = vmcu_reg_get(a->cssl);
        unsigned nsel = 0;
        for (unsigned b = 0; b < 16; b++)
            nsel += (sel >> b) & 1u;
        if (nsel) {
            unsigned want = ((c2 & ALTS) ? i / 2 : i) % nsel;
            for (unsigned b = 0; b < 16; b++)
                if ((sel >> b) & 1u) {
                    if (want == 0)
                        return (int)b;
                    want--;
                }
        }
    }
    return chs & 15;
}

/* The formatted result of converting position i's input now. */
static uint16_t convert(vmcu_adc_t *a, unsigned i)
{
    int neg;
    int ch = channel(a, i, &neg);
    unsigned vcfg = (vmcu_reg_get(a->con2) >> VCFG_SHIFT) & 7u;
    int64_t vrefp = (vcfg == 1 || vcfg == 3) ? vmcu_analog_uv[VMCU_AN_VREFP]
                                             : vmcu_analog_uv[VMCU_AN_AVDD];
    int64_t vrefn = (vcfg == 2 || vcfg == 3) ? vmcu_analog_uv[VMCU_AN_VREFN] : 0;
    int64_t vin = vmcu_analog_uv[ch];
    int64_t vneg = neg ? vmcu_analog_uv[1] : vrefn;
    int64_t span = vrefp - vrefn;
    int64_t code; /* the division, remembered: the inputs rarely change between samples */
    if (vin == a->memo_vin && vneg == a->memo_vneg && span == a->memo_span) {
        code = a->memo_code;
    } else {
        code = span > 0 ? ((vin - vneg) * 1024) / span : 0;
        a->memo_vin = vin;
        a->memo_vneg = vneg;
        a->memo_span = span;
        a->memo_code = code;
    }
    if (code < 0)
        code = 0;
    if (code > 1023)
        code = 1023;
    switch ((vmcu_reg_get(a->con1) >> FORM_SHIFT) & 3u) {
    case 1:
        return (uint16_t)(int16_t)(code - 512);
    case 2:
        return (uint16_t)(code << 6);
    case 3:
        return (uint16_t)((uint16_t)(int16_t)(code - 512) << 6);
    default:
        return (uint16_t)code;
    }
}

static unsigned slot(const vmcu_adc_t *a, uint64_t seq_no, unsigned pos)
{
    if (vmcu_reg_get(a->con2) & BUFM)
        return (unsigned)((seq_no & 1u) * 8u + pos) & 15u;
    return pos & 15u;
}

static vmcu_time_t completion(const vmcu_adc_t *a, uint64_t k)
{
    return a->t_start + ((k + 1) * a->cycle2 + 1) / 2;
}

static vmcu_time_t sample_end(const vmcu_adc_t *a, uint64_t k)
{
    return a->t_start + (k * a->cycle2 + samc(a) * tad2(a) + 1) / 2;
}

/* Conversions completed by now. */
static uint64_t completed(const vmcu_adc_t *a)
{
    if (vmcu_now < a->t_start)
        return 0;
    uint64_t h = (vmcu_now - a->t_start) * 2;
    return h / a->cycle2; /* k completes when (k + 1) * cycle2 <= 2 * elapsed, give or take 1 */
}

/* Conversions whose completion time is at or before now (t_start and cycle2 are fixed while
 * the memo is valid: start_continuous() drops it). */
static uint64_t completed_exactly(vmcu_adc_t *a)
{
    if (a->memo_now == vmcu_now)
        return a->memo_k;
    uint64_t K = completed(a);
    while (K > 0 && completion(a, K - 1) > vmcu_now)
        K--;
    a->memo_now = vmcu_now;
    a->memo_k = K;
    return K;
}

/* Continuous mode: store every result due by now. */
static void advance(vmcu_adc_t *a)
{
    if (!a->continuous)
        return;
    uint64_t K = completed_exactly(a);
    if (K <= a->done_k)
        return;
    unsigned n = smpi1(a);
    uint64_t from = a->done_k;
    if (K - from > 2u * n)
        from = K - 2u * n; /* older results are overwritten anyway */
    int irq = 0;
    /* Without ALTS or CSCNA every position converts the same input, at this same instant. */
    int one_input = !(vmcu_reg_get(a->con2) & (ALTS | CSCNA));
    int have = 0;
    uint16_t v_one = 0;
    for (uint64_t k = from; k < K; k++) {
        unsigned pos = (unsigned)(k % n);
        uint16_t v;
        if ((int64_t)k == a->inflight_k) {
            v = a->inflight_v;
        } else if (one_input) {
            if (!have) {
                v_one = convert(a, pos);
                have = 1;
            }
            v = v_one;
        } else {
            v = convert(a, pos);
        }
        vmcu_reg_set((uint16_t)(a->buf0 + 2 * slot(a, k / n, pos)), v);
        if (pos == n - 1)
            irq = 1;
    }
    if (a->done_k < from)
        irq = 1; /* the skipped stretch (over SMPI+1 results) held an interrupting one */
    a->done_k = K;
    a->inflight_k = -1;
    if (irq)
        vmcu_irq_raise(a->irq);
}

static void show_status(vmcu_adc_t *a)
{
    uint16_t c1 = vmcu_reg_get(a->con1);
    if (a->continuous) {
        uint64_t K = a->done_k;
        /* Sampling (SAMP=1, DONE=1) from one completion until the next conversion starts. */
        int sampling = vmcu_now < sample_end(a, K);
        c1 = (uint16_t)(sampling ? (c1 | SAMP | (K ? DONE : 0)) : (c1 & ~(SAMP | DONE)));
        vmcu_reg_set(a->con1, c1);
        unsigned n = smpi1(a);
        vmcu_reg_bits(a->con2, BUFS, (vmcu_reg_get(a->con2) & BUFM) && ((K / n) & 1u));
    }
}

static void schedule(vmcu_adc_t *a)
{
    vmcu_source_at(&a->src, VMCU_NEVER);
    if (a->continuous) {
        if (vmcu_irq_flag(a->irq))
            return;
        unsigned n = smpi1(a);
        uint64_t k = a->done_k + (n - 1 - a->done_k % n);
        vmcu_source_at(&a->src, completion(a, k));
    } else if (a->state == 2 || (a->state == 1 && a->t_conv != VMCU_NEVER)) {
        vmcu_source_at(&a->src, a->t_conv);
    }
}

static void start_continuous(vmcu_adc_t *a)
{
    a->continuous = 1;
    a->t_start = vmcu_now;
    a->cycle2 = (samc(a) + 12u) * tad2(a);
    a->done_k = 0;
    a->inflight_k = -1;
    a->memo_now = VMCU_NEVER;
}

/* Re-read the configuration after a write. */
static void reconfigure(vmcu_adc_t *a, uint16_t old1)
{
    uint16_t c1 = vmcu_reg_get(a->con1);
    unsigned ssrc = (c1 >> SSRC_SHIFT) & 7u;
    int on = (c1 & ADON) != 0;
    int cont = on && (c1 & ASAM) && ssrc == 7;
    if (a->continuous)
        advance(a);
    if (cont) {
        start_continuous(a); /* any change restarts the sequence at buffer 0 */
    } else {
        a->continuous = 0;
        if (!on) {
            a->state = 0;
        } else if (ssrc != 0 && ssrc != 7) {
            if (!a->warned_ssrc) {
                fprintf(stderr, "vmcu: ADC trigger SSRC=%u is not modelled\n", ssrc);
                a->warned_ssrc = 1;
            }
        } else if ((c1 & SAMP) && !(old1 & SAMP)) {
            a->state = 1; /* sampling */
            a->t_conv = ssrc == 7 ? vmcu_now + (samc(a) * tad2(a) + 1) / 2 : VMCU_NEVER;
        } else if (!(c1 & SAMP) && (old1 & SAMP) && a->state == 1 && ssrc == 0) {
            a->state = 2; /* software ends sampling: convert */
            a->conv_v = convert(a, a->seq_pos);
            a->t_conv = vmcu_now + (12u * tad2(a) + 1) / 2;
            vmcu_reg_bits(a->con1, DONE, 0);
        }
    }
    schedule(a);
}

static void fire(vmcu_source_t *s)
{
    vmcu_adc_t *a = (vmcu_adc_t *)s;
    if (a->continuous) {
        advance(a);
        schedule(a);
        return;
    }
    if (a->state == 1) { /* auto-convert: sampling time is over */
        a->state = 2;
        a->conv_v = convert(a, a->seq_pos);
        a->t_conv = vmcu_now + (12u * tad2(a) + 1) / 2;
        vmcu_reg_bits(a->con1, SAMP, 0);
    } else if (a->state == 2) {
        unsigned n = smpi1(a);
        vmcu_reg_set((uint16_t)(a->buf0 + 2 * slot(a, a->seq_no, a->seq_pos)), a->conv_v);
        vmcu_reg_bits(a->con1, DONE, 1);
        if (++a->seq_pos >= n) {
            a->seq_pos = 0;
            a->seq_no++;
            vmcu_irq_raise(a->irq);
        }
        a->state = 0;
        uint16_t c1 = vmcu_reg_get(a->con1);
        if (c1 & ASAM) { /* sampling restarts by itself */
            vmcu_reg_bits(a->con1, SAMP, 1);
            a->state = 1;
            a->t_conv = ((c1 >> SSRC_SHIFT) & 7u) == 7
                            ? vmcu_now + (samc(a) * tad2(a) + 1) / 2
                            : VMCU_NEVER;
        }
    }
    schedule(a);
}

static void con_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    vmcu_adc_t *a = ctx;
    (void)val;
    reconfigure(a, addr == a->con1 ? old : vmcu_reg_get(a->con1));
}

static void buf_refresh(void *ctx, uint16_t addr)
{
    (void)addr;
    advance(ctx);
}

static void con1_refresh(void *ctx, uint16_t addr)
{
    (void)addr;
    advance(ctx);
    show_status(ctx);
}

static void flag_cleared(void *ctx)
{
    vmcu_adc_t *a = ctx;
    advance(a);
    schedule(a);
}

/* An analog input is about to change: results due so far use the old level, and so does a
 * conversion whose sampling has already ended. */
static void analog_before_change(void)
{
    vmcu_adc_t *a = the_adc;
    if (a == NULL || !a->continuous)
        return;
    advance(a);
    uint64_t k = a->done_k;
    if (sample_end(a, k) <= vmcu_now && completion(a, k) > vmcu_now) {
        a->inflight_k = (int64_t)k;
        a->inflight_v = convert(a, (unsigned)(k % smpi1(a)));
    }
}

static void adc_reset(void *ctx)
{
    vmcu_adc_t *a = ctx;
    a->continuous = 0;
    a->state = 0;
    a->seq_pos = 0;
    a->seq_no = 0;
    a->inflight_k = -1;
    a->memo_now = VMCU_NEVER;
    a->memo_vin = a->memo_vneg = a->memo_span = a->memo_code = 0; /* span 0 converts to 0 */
    vmcu_source_at(&a->src, VMCU_NEVER);
}

void vmcu_adc_attach(vmcu_adc_t *a, uint16_t buf0, uint16_t con1, uint16_t con2, uint16_t con3,
                     uint16_t chs, uint16_t pcfg, uint16_t cssl, const char *irq)
{
    a->src.name = "ADC";
    a->src.fire = fire;
    a->buf0 = buf0;
    a->con1 = con1;
    a->con2 = con2;
    a->con3 = con3;
    a->chs = chs;
    a->pcfg = pcfg;
    a->cssl = cssl;
    a->irq = vmcu_irq_find(irq);
    vmcu_source_add(&a->src);
    vmcu_reg_hooks_t hc1 = {.ctx = a, .refresh = con1_refresh, .write = con_write};
    vmcu_reg_hooks_t hc = {.ctx = a, .write = con_write};
    vmcu_reg_hooks_t hb = {.ctx = a, .refresh = buf_refresh};
    vmcu_reg_hook(con1, &hc1);
    vmcu_reg_hook(con2, &hc);
    vmcu_reg_hook(con3, &hc);
    vmcu_reg_hook(chs, &hc);
    vmcu_reg_hook(cssl, &hc);
    for (unsigned i = 0; i < 16; i++)
        vmcu_reg_hook((uint16_t)(buf0 + 2 * i), &hb);
    vmcu_irq_on_clear(a->irq, flag_cleared, a);
    vmcu_on_reset(adc_reset, a);
    the_adc = a;
    vmcu_analog_before_change = analog_before_change;
}
