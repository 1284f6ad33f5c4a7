/*
 * The supervisor's 1 ms heartbeat (TMR1 -> RB5 -> every motor controller's INT0), emulated
 * when the bench has no supervisor node. The pulse of period k rises at k * period - width -
 * early(k) and falls at k * period - early(k), early(k) uniform in [0, jitter] from a seeded
 * generator; periods can be missed (a window of them) or the beat stopped and resumed.
 * Pulses are queued into the nodes' inputs a quantum ahead, at their exact times.
 */
#ifndef ENGINE_HEARTBEAT_H
#define ENGINE_HEARTBEAT_H

#include <stdint.h>

#define HB_MAX_SINKS 8
#define HB_MAX_GAPS 64

typedef struct {
    uint64_t period_ns, width_ns, jitter_ns;
    uint64_t rng;
    unsigned nsinks;
    unsigned sink_node[HB_MAX_SINKS];
    void *sink_pin[HB_MAX_SINKS];
    int64_t next_period; /* the next period whose pulse is not yet queued */
    /* Periods without a pulse: [first, end), end < 0 for ever (a stopped beat). */
    int64_t gap_first[HB_MAX_GAPS], gap_end[HB_MAX_GAPS];
    unsigned ngaps;
    uint64_t sent, missed;
} heartbeat_t;

/* Start at period 1 (the first rising edge at period - width). */
void heartbeat_init(heartbeat_t *hb, uint64_t period_ns, uint64_t width_ns, uint64_t jitter_ns,
                    uint64_t seed);
/* No pulse in periods [first, first + count); count < 0: from first on, until resumed. */
int heartbeat_gap(heartbeat_t *hb, int64_t first, int64_t count);
/* End an open-ended gap: pulses again from period `first` on. */
void heartbeat_resume(heartbeat_t *hb, int64_t first);
/* The next pulse whose rising edge is before `before_ns`: 1 and its edges (the period is
 * consumed), or 0. Missed periods are skipped (and counted). */
int heartbeat_next(heartbeat_t *hb, uint64_t before_ns, uint64_t *rise, uint64_t *fall);

#endif /* ENGINE_HEARTBEAT_H */
