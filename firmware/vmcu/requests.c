/*
 * The control link's message codec, shared by every driver of a vmcu (the engine's node
 * interface, firmware/vmcu/node.c): requests that queue timed inputs or read firmware state
 * are decoded and applied here, and outputs (the event log, answers, errors) are encoded into
 * one output buffer the driver passes on. Frames and messages: link.h, docs/vmcu.md.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "debug_vars.h"
#include "link.h"
#include "periph.h"

#pragma weak debug_vars
#pragma weak debug_var_count

static uint8_t *obuf;
static size_t olen, ocap;

/* ------------------------------------------------------------------ output frames */

static void ensure(size_t more)
{
    if (olen + more <= ocap)
        return;
    size_t cap = ocap ? ocap : 1 << 16;
    while (cap < olen + more)
        cap *= 2;
    uint8_t *p = realloc(obuf, cap);
    if (p == NULL) {
        fprintf(stderr, "vmcu: out of memory for link output\n");
        exit(VMCU_EXIT_USAGE);
    }
    obuf = p;
    ocap = cap;
}

static void put_u8(uint8_t v)
{
    obuf[olen++] = v;
}

static void put_le(uint64_t v, unsigned n)
{
    for (unsigned i = 0; i < n; i++)
        obuf[olen++] = (uint8_t)(v >> (8 * i));
}

static void put_str(const char *s)
{
    size_t n = strlen(s);
    memcpy(obuf + olen, s, n);
    olen += n;
}

/* Start a frame of payload length len. */
static void frame(uint8_t type, size_t len)
{
    ensure(3 + len);
    put_u8(type);
    put_le(len, 2);
}

const uint8_t *vmcu_link_output(size_t *len)
{
    *len = olen;
    return obuf;
}

void vmcu_link_output_clear(void)
{
    olen = 0;
}

void vmcu_link_put_frame(uint8_t type, const uint8_t *payload, size_t len)
{
    frame(type, len);
    memcpy(obuf + olen, payload, len);
    olen += len;
}

void vmcu_link_error(uint8_t code, const char *what, const char *name)
{
    char text[160];
    snprintf(text, sizeof text, "%s%s%s", what, name ? ": " : "", name ? name : "");
    frame(LINK_ERROR, 1 + strlen(text));
    put_u8(code);
    put_str(text);
}

void vmcu_link_encode_events(void)
{
    size_t n;
    const vmcu_event_t *ev = vmcu_out_events(&n);
    for (size_t i = 0; i < n; i++) {
        const vmcu_event_t *e = &ev[i];
        uint64_t t = vmcu_cycles_to_ns(e->t);
        switch (e->type) {
        case VMCU_EV_UART_TX:
            frame(LINK_UART_TX, 10);
            put_le(t, 8);
            put_u8(e->a);
            put_u8(e->b);
            break;
        case VMCU_EV_PIN:
            frame(LINK_PIN, 9 + strlen(e->name));
            put_le(t, 8);
            put_u8(e->a);
            put_str(e->name);
            break;
        case VMCU_EV_PWM:
            frame(LINK_PWM, 14);
            put_le(t, 8);
            put_u8(e->a);
            put_u8(e->b);
            put_le(e->c, 2);
            put_le(e->d, 2);
            break;
        case VMCU_EV_TRAP:
            frame(LINK_TRAP, 9 + strlen(e->name));
            put_le(t, 8);
            put_u8(e->a);
            put_str(e->name);
            break;
        case VMCU_EV_HANG:
            frame(LINK_HANG, 12 + strlen(e->name));
            put_le(t, 8);
            put_le(e->count, 4);
            put_str(e->name);
            break;
        case VMCU_EV_I2C:
            frame(LINK_I2C_EVENT, 15);
            put_le(t, 8);
            put_u8(e->a);
            put_u8((uint8_t)e->d);
            put_le(e->c, 2);
            put_u8(e->b);
            put_le(e->count, 2);
            break;
        case VMCU_EV_RESET:
            frame(LINK_RESET_EVENT, 11 + strlen(e->name));
            put_le(t, 8);
            put_u8(e->a);
            put_le(e->c, 2);
            put_str(e->name);
            break;
        case VMCU_EV_TORN:
            frame(LINK_TORN, 9 + strlen(e->name));
            put_le(t, 8);
            put_u8(e->a);
            put_str(e->name);
            break;
        case VMCU_EV_OC:
            frame(LINK_OC, 18);
            put_le(t, 8);
            put_u8(e->a);
            put_u8(e->b);
            put_le(e->c, 2);
            put_le(e->d, 2);
            put_le(e->count, 4);
            break;
        default:
            break;
        }
    }
    vmcu_out_clear();
}

/* ------------------------------------------------------------------ requests */

/* Copy the name at p..p+n into buf. */
static const char *name_of(const uint8_t *p, size_t n, char *buf, size_t cap)
{
    if (n >= cap)
        n = cap - 1;
    memcpy(buf, p, n);
    buf[n] = '\0';
    return buf;
}

/* An input time: ceil(ns * Fcy / 1e9), which must not be in the past. */
static int at(uint64_t ns, vmcu_time_t *t)
{
    *t = vmcu_ns_to_cycles(ns);
    if (*t < vmcu_now) {
        vmcu_link_error(LINK_ERR_PAST, "time before the current virtual time", NULL);
        return -1;
    }
    return 0;
}

static void read_var(const char *name)
{
    const debug_var_t *v = NULL;
    if (&debug_var_count != NULL && debug_vars != NULL)
        for (unsigned i = 0; i < debug_var_count; i++)
            if (strcmp(debug_vars[i].name, name) == 0)
                v = &debug_vars[i];
    if (v == NULL) {
        vmcu_link_error(LINK_ERR_NAME, "no such debug variable", name);
        return;
    }
    int64_t val = 0;
    switch (v->type) {
    case DBG_I8:
        val = *(const volatile int8_t *)v->addr;
        break;
    case DBG_U8:
        val = *(const volatile uint8_t *)v->addr;
        break;
    case DBG_I16:
        val = *(const volatile int16_t *)v->addr;
        break;
    case DBG_U16:
        val = *(const volatile uint16_t *)v->addr;
        break;
    case DBG_I32:
        val = *(const volatile int32_t *)v->addr;
        break;
    case DBG_U32:
        val = *(const volatile uint32_t *)v->addr;
        break;
    default:
        vmcu_link_error(LINK_ERR_NAME, "debug variable of unknown type", name);
        return;
    }
    frame(LINK_VAR, 9 + strlen(name));
    put_le((uint64_t)val, 8);
    put_u8(v->type);
    put_str(name);
}

static void read_sfr(const char *name)
{
    uint16_t val, addr;
    if (vmcu_reg_peek(name, &val, &addr) != 0) {
        vmcu_link_error(LINK_ERR_NAME, "no such register", name);
        return;
    }
    frame(LINK_SFR, 4 + strlen(name));
    put_le(val, 2);
    put_le(addr, 2);
    put_str(name);
}

static int analog_channel(const char *name)
{
    if (strcmp(name, "VREF+") == 0)
        return VMCU_AN_VREFP;
    if (strcmp(name, "VREF-") == 0)
        return VMCU_AN_VREFN;
    if (strcmp(name, "AVDD") == 0)
        return VMCU_AN_AVDD;
    if (name[0] == 'A' && name[1] == 'N') {
        char *end;
        long ch = strtol(name + 2, &end, 10);
        if (end != name + 2 && *end == '\0' && ch >= 0 && ch < VMCU_AN_CHANNELS)
            return (int)ch;
    }
    return -1;
}

/* Handle one timed-input or read request; answers and errors go to the output buffer. */
void vmcu_link_request(uint8_t type, const uint8_t *p, size_t n)
{
    char name[64];
    vmcu_time_t t, t1;
    switch (type) {
    case LINK_SET_PIN:
    case LINK_PULSE:
    case LINK_PERIODIC: {
        size_t fixed = type == LINK_SET_PIN ? 9 : type == LINK_PULSE ? 16 : 24;
        if (n <= fixed)
            break;
        vmcu_pin_t *pin = vmcu_board_pin(name_of(p + fixed, n - fixed, name, sizeof name));
        if (pin == NULL) {
            vmcu_link_error(LINK_ERR_NAME, "no such pin", name);
            return;
        }
        if (at(vmcu_le(p, 8), &t) != 0)
            return;
        int rc;
        if (type == LINK_SET_PIN) {
            rc = vmcu_input_pin(t, pin, p[8]);
        } else if (type == LINK_PULSE) {
            vmcu_time_t w = vmcu_ns_to_cycles(vmcu_le(p + 8, 8));
            rc = vmcu_input_pin(t, pin, 1) || vmcu_input_pin(t + (w ? w : 1), pin, 0);
        } else {
            rc = vmcu_input_periodic(t, pin, vmcu_ns_to_cycles(vmcu_le(p + 8, 8)),
                                     vmcu_ns_to_cycles(vmcu_le(p + 16, 8)));
        }
        if (rc != 0)
            vmcu_link_error(LINK_ERR_FULL, "pin input rejected", name);
        return;
    }
    case LINK_ENCODER:
        if (n != 21)
            break;
        if (at(vmcu_le(p, 8), &t) != 0)
            return;
        if (p[20] > 1 || vmcu_board_encoder[p[20]] == NULL) {
            vmcu_link_error(LINK_ERR_NAME, "no such encoder", NULL);
            return;
        }
        if (vmcu_encoder_segment(vmcu_board_encoder[p[20]], t, (int32_t)vmcu_le(p + 16, 4),
                                 vmcu_ns_to_cycles(vmcu_le(p + 8, 8))) != 0)
            vmcu_link_error(LINK_ERR_FULL, "encoder queue full", NULL);
        return;
    case LINK_ANALOG: {
        if (n <= 12)
            break;
        int ch = analog_channel(name_of(p + 12, n - 12, name, sizeof name));
        if (ch < 0) {
            vmcu_link_error(LINK_ERR_NAME, "no such analog input", name);
            return;
        }
        if (at(vmcu_le(p, 8), &t) != 0)
            return;
        if (vmcu_input_analog(t, ch, (int32_t)vmcu_le(p + 8, 4)) != 0)
            vmcu_link_error(LINK_ERR_FULL, "analog input rejected", name);
        return;
    }
    case LINK_UART_RX: {
        if (n < 13 || (n - 13) % 2 != 0)
            break;
        struct vmcu_uart *u = vmcu_device.uart(p[12]);
        if (u == NULL) {
            vmcu_link_error(LINK_ERR_NAME, "no such UART", NULL);
            return;
        }
        if (at(vmcu_le(p, 8), &t) != 0)
            return;
        size_t count = (n - 13) / 2;
        uint8_t bytes[2048], flags[2048];
        if (count > sizeof bytes) {
            vmcu_link_error(LINK_ERR_MALFORMED, "UART_RX carries at most 2048 bytes", NULL);
            return;
        }
        for (size_t i = 0; i < count; i++) {
            bytes[i] = p[13 + 2 * i];
            flags[i] = p[14 + 2 * i];
        }
        if (vmcu_uart_send(u, t, bytes, flags, count, (uint32_t)vmcu_le(p + 8, 4)) != 0)
            vmcu_link_error(LINK_ERR_FULL, "UART wire full", NULL);
        return;
    }
    case LINK_HOLD_IRQ: {
        if (n <= 16)
            break;
        int id = vmcu_irq_find(name_of(p + 16, n - 16, name, sizeof name));
        if (id < 0) {
            vmcu_link_error(LINK_ERR_NAME, "no such interrupt", name);
            return;
        }
        if (at(vmcu_le(p, 8), &t) != 0)
            return;
        t1 = vmcu_ns_to_cycles(vmcu_le(p + 8, 8));
        if (vmcu_irq_hold(id, t, t1) != 0)
            vmcu_link_error(LINK_ERR_FULL, "hold window rejected", name);
        return;
    }
    case LINK_HOLD_MAIN:
        if (n != 16)
            break;
        if (at(vmcu_le(p, 8), &t) != 0)
            return;
        if (vmcu_main_hold(t, vmcu_ns_to_cycles(vmcu_le(p + 8, 8))) != 0)
            vmcu_link_error(LINK_ERR_FULL, "main-loop hold rejected", NULL);
        return;
    case LINK_I2C: {
        if (n < 13)
            break;
        size_t nw = (size_t)vmcu_le(p + 9, 2);
        if (n != 13 + nw)
            break;
        size_t nr = (size_t)vmcu_le(p + 11 + nw, 2);
        struct vmcu_i2c *bus = vmcu_device.i2c != NULL ? vmcu_device.i2c(1) : NULL;
        if (bus == NULL) {
            vmcu_link_error(LINK_ERR_NAME, "no such I2C module", NULL);
            return;
        }
        if (p[8] > 0x7F || nw > VMCU_I2C_MAX || nr > VMCU_I2C_MAX) {
            vmcu_link_error(LINK_ERR_MALFORMED, "I2C: 7-bit address, at most 4096 bytes", NULL);
            return;
        }
        if (at(vmcu_le(p, 8), &t) != 0)
            return;
        if (vmcu_i2c_master(bus, t, p[8], p + 11, nw, nr) != 0)
            vmcu_link_error(LINK_ERR_FULL, "I2C transaction queue full", NULL);
        return;
    }
    case LINK_TIMING: {
        /* mode u8, then block mem sfr entry retfie jitter stretch (u16 each), seed u64 */
        if (n != 23 || p[0] > 1)
            break;
        vmcu_costs_t c = {.block = (uint16_t)vmcu_le(p + 1, 2), .mem = (uint16_t)vmcu_le(p + 3, 2),
                          .sfr = (uint16_t)vmcu_le(p + 5, 2), .entry = (uint16_t)vmcu_le(p + 7, 2),
                          .retfie = (uint16_t)vmcu_le(p + 9, 2),
                          .jitter = (uint16_t)vmcu_le(p + 11, 2),
                          .stretch = (uint16_t)vmcu_le(p + 13, 2)};
        if (vmcu_timing_set(p[0], &c, vmcu_le(p + 15, 8)) != 0)
            vmcu_link_error(LINK_ERR_MALFORMED,
                            "timed mode on a zero-time build (nodes/zero/*.so has no timing "
                            "points): load the node's timed build",
                            NULL);
        return;
    }
    case LINK_RESET:
        if (n != 9)
            break;
        if (at(vmcu_le(p, 8), &t) != 0)
            return;
        if (vmcu_reset_at(t, (enum vmcu_reset_cause)p[8]) != 0)
            vmcu_link_error(LINK_ERR_MALFORMED, "reset cause: 1 power-on, 2 brown-out, 3 MCLR",
                            NULL);
        return;
    case LINK_READ_STATS: {
        if (n != 0)
            break;
        /* cycles now, idle cycles, ISRs, preemptions, resets, register accesses, events */
        const uint64_t v[] = {vmcu_now, vmcu_stats.idle_cycles, vmcu_stats.isr_calls,
                              vmcu_stats.preemptions, vmcu_stats.resets,
                              vmcu_stats.sfr_accesses, vmcu_stats.events};
        uint8_t buf[sizeof v];
        for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
            for (unsigned k = 0; k < 8; k++)
                buf[8 * i + k] = (uint8_t)(v[i] >> (8 * k));
        vmcu_link_put_frame(LINK_STATS, buf, sizeof buf);
        return;
    }
    case LINK_READ_VAR:
        read_var(name_of(p, n, name, sizeof name));
        return;
    case LINK_READ_SFR:
        read_sfr(name_of(p, n, name, sizeof name));
        return;
    default:
        break;
    }
    vmcu_link_error(LINK_ERR_MALFORMED, "malformed request", NULL);
}

