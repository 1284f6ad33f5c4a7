/*
 * The quadrature encoder on the motor shaft, as the board presents it to the MCU: motion is
 * queued as segments of (counts, duration) and each segment's |counts| edges are spread
 * evenly, edge k of n at t0 + ceil(k * dur / n). The signal is never stepped edge by edge:
 * the phase, the level of A and B and the time of the next edge of a given kind are computed
 * from the segment, so a fast wheel costs nothing until a model (QEI, input capture) needs an
 * event.
 *
 * Phase p counts edges (4x). Forward (A leads B): p = 0 A=0 B=0, 1 A=1 B=0, 2 A=1 B=1,
 * 3 A=0 B=1. The edge between phases L and L+1 moves A when L is even, B when L is odd.
 */
#include <string.h>

#include "vmcu.h"

__extension__ typedef unsigned __int128 u128;

static unsigned mod4(int64_t v)
{
    return (unsigned)((uint64_t)v & 3u); /* two's complement: the floored remainder */
}

static int active(const vmcu_encoder_t *enc)
{
    return enc->cur.n > 0 || enc->cur.dur > 0;
}

static vmcu_time_t next_of(const vmcu_encoder_t *enc)
{
    if (active(enc))
        return enc->cur.t0 + enc->cur.dur;
    return enc->count ? enc->q[enc->head].t0 : VMCU_NEVER;
}

static void notify(vmcu_encoder_t *enc, int before)
{
    for (unsigned i = 0; i < enc->nlisten; i++)
        enc->listen[i](enc->listen_ctx[i], before);
}

static void fire(vmcu_source_t *s)
{
    vmcu_encoder_t *enc = (vmcu_encoder_t *)s;
    int told = 0;
    for (;;) {
        if (active(enc) && enc->cur.t0 + enc->cur.dur <= vmcu_now) {
            if (!told++)
                notify(enc, 1);
            enc->ph0 += (int64_t)enc->cur.dir * enc->cur.n;
            memset(&enc->cur, 0, sizeof enc->cur);
            continue;
        }
        if (!active(enc) && enc->count && enc->q[enc->head].t0 <= vmcu_now) {
            if (!told++)
                notify(enc, 1);
            enc->cur = enc->q[enc->head];
            enc->head = (enc->head + 1) % VMCU_ENC_QUEUE;
            enc->count--;
            continue;
        }
        break;
    }
    if (told)
        notify(enc, 0);
    vmcu_source_at(s, next_of(enc));
}

static void enc_reset(void *ctx)
{
    vmcu_encoder_t *enc = ctx;
    enc->head = enc->count = 0;
    memset(&enc->cur, 0, sizeof enc->cur);
    enc->ph0 = 0;
    enc->tail = 0;
    vmcu_source_at(&enc->src, VMCU_NEVER);
}

void vmcu_encoder_init(vmcu_encoder_t *enc, const char *name)
{
    memset(enc, 0, sizeof *enc);
    enc->src.name = name;
    enc->src.fire = fire;
    vmcu_source_add(&enc->src);
    enc->src.world = 1; /* the motor turns on through a reset of the chip */
    vmcu_on_power_on(enc_reset, enc);
}

int vmcu_encoder_segment(vmcu_encoder_t *enc, vmcu_time_t t, int32_t counts, vmcu_time_t dur)
{
    if (enc->count == VMCU_ENC_QUEUE || t < vmcu_now)
        return -1;
    vmcu_time_t start = t > enc->tail ? t : enc->tail;
    vmcu_enc_seg_t *sg = &enc->q[(enc->head + enc->count) % VMCU_ENC_QUEUE];
    sg->t0 = start;
    sg->dur = dur;
    sg->n = counts < 0 ? (uint32_t)(-(int64_t)counts) : (uint32_t)counts;
    sg->dir = counts < 0 ? -1 : 1;
    enc->count++;
    enc->tail = start + dur;
    vmcu_source_at(&enc->src, next_of(enc));
    return 0;
}

void vmcu_encoder_listen(vmcu_encoder_t *enc, void (*fn)(void *ctx, int before), void *ctx)
{
    if (enc->nlisten < VMCU_ENC_LISTENERS) {
        enc->listen[enc->nlisten] = fn;
        enc->listen_ctx[enc->nlisten] = ctx;
        enc->nlisten++;
    }
}

uint32_t vmcu_encoder_done(const vmcu_encoder_t *enc, vmcu_time_t t)
{
    const vmcu_enc_seg_t *c = &enc->cur;
    if (c->n == 0 || t < c->t0)
        return 0;
    if (c->dur == 0)
        return c->n;
    uint64_t dt = t - c->t0;
    if (dt >= c->dur)
        return c->n;
    uint64_t k = dt < (1ull << 32) ? dt * c->n / c->dur /* no overflow: n < 2^32 */
                                   : (uint64_t)(((u128)dt * c->n) / c->dur);
    return k >= c->n ? c->n : (uint32_t)k;
}

vmcu_time_t vmcu_encoder_edge_time(const vmcu_encoder_t *enc, uint32_t k)
{
    const vmcu_enc_seg_t *c = &enc->cur;
    if (c->dur < (1ull << 32))
        return c->t0 + ((uint64_t)k * c->dur + c->n - 1) / c->n;
    return c->t0 + (vmcu_time_t)(((u128)k * c->dur + c->n - 1) / c->n);
}

unsigned vmcu_encoder_edge_class(const vmcu_encoder_t *enc, uint32_t k)
{
    int64_t L = enc->cur.dir > 0 ? enc->ph0 + (int64_t)k - 1 : enc->ph0 - (int64_t)k;
    return mod4(L);
}

int vmcu_encoder_edge_is(const vmcu_encoder_t *enc, uint32_t k, int b, int edge)
{
    unsigned r = vmcu_encoder_edge_class(enc, k);
    if ((int)(r & 1u) != b)
        return 0;
    int rising = enc->cur.dir > 0 ? (r < 2) : (r >= 2);
    return (edge & (rising ? VMCU_EDGE_RISE : VMCU_EDGE_FALL)) != 0;
}

uint32_t vmcu_encoder_next_edge(const vmcu_encoder_t *enc, uint32_t after, int b, int edge)
{
    const vmcu_enc_seg_t *c = &enc->cur;
    uint32_t best = UINT32_MAX;
    /* Edge k has class (L mod 4): forward L = ph0 + k - 1, backward L = ph0 - k. Class r is
     * channel r & 1, rising for r < 2 going forward and for r >= 2 going backward. */
    for (unsigned r = (unsigned)b; r < 4; r += 2) {
        int rising = c->dir > 0 ? (r < 2) : (r >= 2);
        if (!(edge & (rising ? VMCU_EDGE_RISE : VMCU_EDGE_FALL)))
            continue;
        unsigned want = c->dir > 0 ? mod4((int64_t)r - enc->ph0 + 1) : mod4(enc->ph0 - (int64_t)r);
        uint64_t k = (uint64_t)after + 1u;
        k += (want - (unsigned)(k & 3u)) & 3u;
        if (k <= c->n && k < best)
            best = (uint32_t)k;
    }
    return best;
}

int64_t vmcu_encoder_phase(const vmcu_encoder_t *enc, vmcu_time_t t)
{
    return enc->ph0 + (int64_t)enc->cur.dir * vmcu_encoder_done(enc, t);
}

int vmcu_encoder_level(const vmcu_encoder_t *enc, vmcu_time_t t, int b)
{
    unsigned p = mod4(vmcu_encoder_phase(enc, t));
    return b ? (p >= 2) : (p == 1 || p == 2);
}
