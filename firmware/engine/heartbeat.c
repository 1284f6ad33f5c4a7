#include "heartbeat.h"

/* splitmix64: small, seedable, and the same numbers on every machine. */
static uint64_t next_random(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [0, bound] without modulo bias. */
static uint64_t uniform(uint64_t *state, uint64_t bound)
{
    if (bound == UINT64_MAX)
        return next_random(state);
    uint64_t n = bound + 1, limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t r;
    do {
        r = next_random(state);
    } while (r >= limit);
    return r % n;
}

void heartbeat_init(heartbeat_t *hb, uint64_t period_ns, uint64_t width_ns, uint64_t jitter_ns,
                    uint64_t seed)
{
    hb->period_ns = period_ns;
    hb->width_ns = width_ns;
    hb->jitter_ns = jitter_ns;
    hb->rng = seed;
    hb->next_period = 1;
    hb->ngaps = 0;
    hb->sent = hb->missed = 0;
}

int heartbeat_gap(heartbeat_t *hb, int64_t first, int64_t count)
{
    if (hb->ngaps == HB_MAX_GAPS)
        return -1;
    hb->gap_first[hb->ngaps] = first;
    hb->gap_end[hb->ngaps] = count < 0 ? -1 : first + count;
    hb->ngaps++;
    return 0;
}

void heartbeat_resume(heartbeat_t *hb, int64_t first)
{
    for (unsigned i = 0; i < hb->ngaps; i++)
        if (hb->gap_end[i] < 0)
            hb->gap_end[i] = first > hb->gap_first[i] ? first : hb->gap_first[i];
}

static int missed(const heartbeat_t *hb, int64_t period)
{
    for (unsigned i = 0; i < hb->ngaps; i++)
        if (hb->gap_first[i] <= period && (hb->gap_end[i] < 0 || period < hb->gap_end[i]))
            return 1;
    return 0;
}

int heartbeat_next(heartbeat_t *hb, uint64_t before_ns, uint64_t *rise, uint64_t *fall)
{
    for (;;) {
        int64_t k = hb->next_period;
        uint64_t end = (uint64_t)k * hb->period_ns;
        /* The earliest this period's edge can be: decide nothing before that is near. */
        if (end - hb->width_ns - hb->jitter_ns >= before_ns)
            return 0;
        hb->next_period = k + 1;
        if (missed(hb, k)) {
            hb->missed++;
            continue;
        }
        uint64_t early = hb->jitter_ns ? uniform(&hb->rng, hb->jitter_ns) : 0;
        *fall = end - early;
        *rise = *fall - hb->width_ns;
        hb->sent++;
        return 1;
    }
}
