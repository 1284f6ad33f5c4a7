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
 * registers (sfr.c), anything else is a variable an ISR shares, a data point. In the
 * sanitizer build AddressSanitizer's checks are calls, and they come here first too.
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

/* ------------------------------------------------------------------ the sanitizer build */

/* AddressSanitizer's own checks (libasan), called after the vmcu has seen the access. */
#define ASAN(kind, size) \
    void __asan_##kind##size(uintptr_t p); \
    void vmcu_asan_##kind##size(uintptr_t p); \
    void vmcu_asan_##kind##size(uintptr_t p) \
    { \
        vmcu_asan_access((const void *)p, #kind[0] == 's'); \
        __asan_##kind##size(p); \
    }

#if defined(__SANITIZE_ADDRESS__)
/* A data access of the firmware outside its stack costs a data point, as in the timed build;
 * a register access is a register access. */
static void vmcu_asan_access(const void *p, int store)
{
    int w = sfr_word(p);
    if (w >= 0) {
        if (store)
            vmcu_sfr_write((unsigned)w);
        else
            vmcu_sfr_read((unsigned)w);
        return;
    }
    if (!vmcu_on_firmware_stack(p))
        data_point();
}
ASAN(load, 1)
ASAN(load, 2)
ASAN(load, 4)
ASAN(load, 8)
ASAN(load, 16)
ASAN(store, 1)
ASAN(store, 2)
ASAN(store, 4)
ASAN(store, 8)
ASAN(store, 16)

/* Accesses of other sizes (a struct copy). */
void __asan_loadN(uintptr_t p, uintptr_t size);
void __asan_storeN(uintptr_t p, uintptr_t size);
void vmcu_asan_loadN(uintptr_t p, uintptr_t size);
void vmcu_asan_loadN(uintptr_t p, uintptr_t size)
{
    vmcu_asan_access((const void *)p, 0);
    __asan_loadN(p, size);
}
void vmcu_asan_storeN(uintptr_t p, uintptr_t size);
void vmcu_asan_storeN(uintptr_t p, uintptr_t size)
{
    vmcu_asan_access((const void *)p, 1);
    __asan_storeN(p, size);
}
#endif
