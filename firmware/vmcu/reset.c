/*
 * Resets in place and the watchdog (docs/vmcu.md "Watchdog and resets").
 *
 * A node's firmware objects are linked with their data sections renamed (fw_data,
 * fw_data_rel, fw_data_rel_local, fw_bss: firmware/vmcu/rules.mk), so the linker gives
 * their bounds. Before main() first runs, the initialised sections are copied; a device
 * reset copies them back and zeroes fw_bss, which is what the C start-up code does on the
 * chip. The SFRs go to their reset values (RCON keeps its flags and gains the cause's), the
 * models reset, and the firmware's stack is abandoned by a longjmp back to the restart
 * point in vmcu_run_firmware(), which calls main() again. Virtual time, the inputs queued by
 * the harness (the world outside the chip) and the control link carry on.
 */
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vmcu.h"
#include "vmcu_sfr.h"

#define SECTION(name) \
    extern unsigned char __start_##name[] __attribute__((weak, visibility("hidden"))); \
    extern unsigned char __stop_##name[] __attribute__((weak, visibility("hidden")));
SECTION(fw_data)
SECTION(fw_data_rel)
SECTION(fw_data_rel_local)
SECTION(fw_bss)

#define NSECT 3
static unsigned char *sect_start[NSECT], *sect_stop[NSECT];
static unsigned char *snapshot[NSECT];
static int snapshot_taken;

static jmp_buf restart;
static int armed;

enum {
    RCON_POR = 1u << 0, RCON_BOR = 1u << 1, RCON_IDLE = 1u << 2, RCON_SLEEP = 1u << 3,
    RCON_WDTO = 1u << 4, RCON_SWDTEN = 1u << 5, RCON_SWR = 1u << 6, RCON_EXTR = 1u << 7,
    RCON_TRAPR = 1u << 15
};
static uint16_t rcon_addr;

static vmcu_source_t wdt_src;

const char *vmcu_reset_cause_name(int cause)
{
    switch (cause) {
    case VMCU_RESET_POR: return "power-on";
    case VMCU_RESET_BOR: return "brown-out";
    case VMCU_RESET_MCLR: return "MCLR";
    case VMCU_RESET_SWR: return "RESET instruction";
    case VMCU_RESET_WDT: return "watchdog time-out";
    case VMCU_RESET_TRAP: return "trap conflict";
    default: return "?";
    }
}

/* Copies that no sanitizer checks: the sections hold the sanitizers' redzones too. */
__attribute__((no_sanitize_address)) static void copy_bytes(unsigned char *dst,
                                                            const unsigned char *src, size_t n)
{
    volatile unsigned char *d = dst;
    for (size_t i = 0; i < n; i++)
        d[i] = src[i];
}

__attribute__((no_sanitize_address)) static void zero_bytes(unsigned char *dst, size_t n)
{
    volatile unsigned char *d = dst;
    for (size_t i = 0; i < n; i++)
        d[i] = 0;
}

static void take_snapshot(void)
{
    if (snapshot_taken)
        return;
    snapshot_taken = 1;
    sect_start[0] = __start_fw_data;
    sect_stop[0] = __stop_fw_data;
    sect_start[1] = __start_fw_data_rel;
    sect_stop[1] = __stop_fw_data_rel;
    sect_start[2] = __start_fw_data_rel_local;
    sect_stop[2] = __stop_fw_data_rel_local;
    for (unsigned i = 0; i < NSECT; i++) {
        size_t n = sect_start[i] ? (size_t)(sect_stop[i] - sect_start[i]) : 0;
        if (n == 0)
            continue;
        snapshot[i] = malloc(n);
        if (snapshot[i] == NULL) {
            fprintf(stderr, "vmcu: out of memory for the firmware's data snapshot\n");
            exit(VMCU_EXIT_USAGE);
        }
        copy_bytes(snapshot[i], sect_start[i], n);
    }
}

static void restore_firmware_data(void)
{
    for (unsigned i = 0; i < NSECT; i++)
        if (snapshot[i] != NULL)
            copy_bytes(sect_start[i], snapshot[i], (size_t)(sect_stop[i] - sect_start[i]));
    if (__start_fw_bss != NULL)
        zero_bytes(__start_fw_bss, (size_t)(__stop_fw_bss - __start_fw_bss));
}

int vmcu_can_reset(void)
{
    return armed;
}

void vmcu_run_firmware(int (*fw_main)(void))
{
    take_snapshot();
    armed = 1;
    /* A device reset comes back here (nothing below setjmp keeps a value across it). */
    setjmp(restart);
    fw_main();
    armed = 0;
}

/* ------------------------------------------------------------------ watchdog */

static const vmcu_config_t erased = {.wdt_on = 1, .wdt_psa = 512, .wdt_psb = 16};

vmcu_time_t vmcu_wdt_period(void)
{
    const vmcu_config_t *c = &vmcu_firmware_config != NULL ? &vmcu_firmware_config : &erased;
    int on = c->wdt_on || (rcon_addr != 0 && (vmcu_reg_get(rcon_addr) & RCON_SWDTEN));
    if (!on)
        return 0;
    /* 2 ms nominal (the LPRC's 512 kHz / 1024) times both prescalers. */
    return (vmcu_time_t)vmcu_fcy / 500u * c->wdt_psa * c->wdt_psb;
}

void vmcu_wdt_clear(void)
{
    vmcu_time_t p = vmcu_wdt_period();
    vmcu_source_at(&wdt_src, p ? vmcu_now + p : VMCU_NEVER);
}

static void wdt_fire(vmcu_source_t *s)
{
    if (vmcu_in_idle) {
        /* A time-out in Idle or Sleep wakes the CPU (WDTO set) and does not reset it. */
        if (rcon_addr != 0)
            vmcu_reg_bits(rcon_addr, RCON_WDTO | RCON_IDLE, 1);
        vmcu_wake_request = 1;
        vmcu_source_at(s, VMCU_NEVER);
        vmcu_wdt_clear();
        return;
    }
    vmcu_source_at(s, VMCU_NEVER);
    vmcu_device_reset(VMCU_RESET_WDT, "watchdog time-out");
}

static void rcon_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)ctx;
    (void)addr;
    if ((old ^ val) & RCON_SWDTEN)
        vmcu_wdt_clear();
}

void vmcu_wdt_attach(void)
{
    const vmcu_reg_info_t *r = vmcu_reg_find("RCON");
    rcon_addr = r ? r->addr : 0;
    if (rcon_addr != 0) {
        vmcu_reg_hooks_t h = {.write = rcon_write};
        vmcu_reg_hook(rcon_addr, &h);
    }
    wdt_src.name = "watchdog";
    wdt_src.fire = wdt_fire;
    vmcu_source_add(&wdt_src);
}

/* ------------------------------------------------------------------ device reset */

void vmcu_device_reset_core(void);

void vmcu_device_reset(enum vmcu_reset_cause cause, const char *why)
{
    if (!armed) {
        /* No restart point (a C test of the models): the reset ends the run. */
        vmcu_event_t ev = {.type = VMCU_EV_TRAP, .a = VMCU_TRAP_RESET, .t = vmcu_now,
                           .name = why};
        vmcu_fatal(VMCU_EXIT_TRAP, &ev);
        abort(); /* vmcu_fatal does not return; the C tests' hook longjmps */
    }
    static const uint16_t bit[] = {0, RCON_POR | RCON_BOR, RCON_BOR, RCON_EXTR, RCON_SWR,
                                   RCON_WDTO, RCON_TRAPR};
    uint16_t old = rcon_addr ? vmcu_reg_get(rcon_addr) : 0;
    uint16_t rcon = cause == VMCU_RESET_POR
                        ? (uint16_t)(RCON_POR | RCON_BOR)
                        : (uint16_t)((old & ~(RCON_SWDTEN | RCON_IDLE | RCON_SLEEP)) | bit[cause]);
    vmcu_device_reset_core();
    if (rcon_addr != 0)
        vmcu_reg_set(rcon_addr, rcon);
    restore_firmware_data();
    vmcu_wdt_clear();
    vmcu_stats.resets++;
    vmcu_event_t ev = {.type = VMCU_EV_RESET, .a = (uint8_t)cause, .c = rcon, .t = vmcu_now,
                       .name = why};
    vmcu_out(&ev);
    vmcu_pins_update();
    longjmp(restart, 1);
}

static void reset_input(void *ctx)
{
    enum vmcu_reset_cause cause = (enum vmcu_reset_cause)(uintptr_t)ctx;
    vmcu_device_reset(cause, vmcu_reset_cause_name(cause));
}

int vmcu_reset_at(vmcu_time_t t, enum vmcu_reset_cause cause)
{
    if (cause != VMCU_RESET_POR && cause != VMCU_RESET_BOR && cause != VMCU_RESET_MCLR)
        return -1;
    return vmcu_input_call(t, reset_input, (void *)(uintptr_t)cause);
}

void vmcu_reset_instruction(void)
{
    vmcu_device_reset(VMCU_RESET_SWR, "RESET instruction");
}
