/*
 * What the firmware's timing points call (docs/vmcu.md "Time").
 *
 * A node's firmware is compiled with the compiler's instrumentation, and the point compiler
 * (tools/points.py) writes the points inline: a block point or a data point adds its cost to
 * vmcu_now and compares the new time with vmcu_deadline, and only when the deadline is met
 * calls vmcu_block_reached() or vmcu_mem_reached() with the cost it added. The deadline is
 * the next event of any model or input, the horizon, the end of a DISI — or 0 whenever every
 * point must come here: after a register store (to commit it), in the zero-time mode or
 * while the engine runs (points do not count), and when arrival fuzzing adds a seeded
 * jitter or stretch to every point.
 *
 * Volatile accesses come here whatever the mode, by address: the SFR file's words are the
 * registers (sfr.c), anything else is a variable an ISR shares, a data point.
 */
#include <stdint.h>

#include "vmcu.h"
#include "vmcu_sfr.h"

/* The word of the SFR file at p, or -1 (p is firmware data). */
static inline int sfr_word(const void *p)
{
    uintptr_t off = (uintptr_t)p - (uintptr_t)vmcu_sfr_mem;
    return off < sizeof vmcu_sfr_mem ? (int)(off >> 1) : -1;
}

void vmcu_block_reached(unsigned cost);
void vmcu_block_reached(unsigned cost)
{
    vmcu_now -= cost; /* the inline code added it already */
    if (!vmcu_points_on)
        return;
    vmcu_point(vmcu_block_cost_of(cost));
}

void vmcu_mem_reached(unsigned cost);
void vmcu_mem_reached(unsigned cost)
{
    vmcu_now -= cost;
    if (!vmcu_points_on)
        return;
    vmcu_stats.mem_points++;
    vmcu_point(vmcu_mem_cost());
}

static inline void data_point(void)
{
    if (__builtin_expect(vmcu_points_on, 0)) {
        vmcu_stats.mem_points++;
        vmcu_point(vmcu_mem_cost());
    }
}

static inline void volatile_read(const void *p)
{
    int w = sfr_word(p);
    if (w >= 0)
        vmcu_sfr_read((unsigned)w);
    else
        data_point();
}

static inline void volatile_write(const void *p)
{
    int w = sfr_word(p);
    if (w >= 0)
        vmcu_sfr_write((unsigned)w);
    else
        data_point();
}

#define VOLATILE(size) \
    void vmcu_vol_read##size(void *p); \
    void vmcu_vol_read##size(void *p) \
    { \
        volatile_read(p); \
    } \
    void vmcu_vol_write##size(void *p); \
    void vmcu_vol_write##size(void *p) \
    { \
        volatile_write(p); \
    }
VOLATILE(1)
VOLATILE(2)
VOLATILE(4)
VOLATILE(8)
VOLATILE(16)

/* A struct copy (ThreadSanitizer's range access): one data point, as before. */
void vmcu_range_access(void *p, unsigned long size);
void vmcu_range_access(void *p, unsigned long size)
{
    (void)size;
    if (sfr_word(p) < 0)
        data_point();
}
