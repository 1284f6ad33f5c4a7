/*
 * UART (FRM section 19), the way the overrun and error tests need it to behave.
 *
 * Receive: bytes the harness puts on the RX wire are clocked in at the sender's line rate
 * (one frame = start + data + parity + stop bits) and land in the 4-deep receive FIFO when
 * their stop bit is complete. URXISEL picks the interrupt point (each byte / 3 in the FIFO /
 * 4 in the FIFO). FERR and PERR describe the byte at the top of the FIFO (the next UxRXREG
 * read). A byte that completes while the FIFO holds four sets OERR; from then on nothing is
 * received until the firmware clears OERR, which also empties the FIFO. A break arrives as
 * 0x00 with FERR; a sender more than 3 % off the receiver's rate gives framing errors.
 *
 * Transmit: UxTXREG writes go to a 4-deep FIFO (UTXBF when full) and from there to the shift
 * register, which needs a frame time at the BRG rate; TRMT is set when both are empty.
 * UTXISEL picks the interrupt point (each transfer to the shift register / the transfer that
 * empties the FIFO); enabling the transmitter sets UxTXIF. Clearing UTXEN aborts the byte in
 * the shift register and empties the FIFO. The TX pin is the UART's only while UARTEN and
 * UTXEN are set (and only the alternate pins when ALTIO=1); otherwise the port decides.
 *
 * Not modelled: auto-baud, wake-up, address detect (ADDEN), transmit break (UTXBRK).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "periph.h"

/* UxMODE */
#define UARTEN 0x8000u
#define ALTIO 0x0400u
#define LPBACK 0x0040u
#define PDSEL_SHIFT 1
#define STSEL 0x0001u
/* UxSTA */
#define UTXISEL 0x8000u
#define UTXEN 0x0400u
#define UTXBF 0x0200u
#define TRMT 0x0100u
#define URXISEL_SHIFT 6
#define RIDLE 0x0010u
#define PERR 0x0008u
#define FERR 0x0004u
#define OERR 0x0002u
#define URXDA 0x0001u

/* A sender further than this from the receiver's rate (per mille) gives framing errors. */
#define BAUD_TOLERANCE_PERMILLE 30u

static unsigned frame_bits(const vmcu_uart_t *u)
{
    uint16_t m = vmcu_reg_get(u->mode);
    unsigned pdsel = (m >> PDSEL_SHIFT) & 3u;
    return 1u + (pdsel == 3 ? 9u : 8u) + (pdsel == 1 || pdsel == 2 ? 1u : 0u) +
           ((m & STSEL) ? 2u : 1u);
}

static uint64_t bit_cycles(const vmcu_uart_t *u)
{
    return 16u * ((uint64_t)vmcu_reg_get(u->brg) + 1u);
}

static int on_wire_pins(const vmcu_uart_t *u)
{
    return ((vmcu_reg_get(u->mode) & ALTIO) != 0) == (u->wired_alt != 0);
}

/* ------------------------------------------------------------------ status */

static void show(vmcu_uart_t *u)
{
    uint16_t s = vmcu_reg_get(u->sta);
    s = (uint16_t)(s & ~(URXDA | FERR | PERR | UTXBF | TRMT));
    if (u->nrx) {
        s |= URXDA;
        if (u->rx[0].ferr)
            s |= FERR;
        if (u->rx[0].perr)
            s |= PERR;
        vmcu_reg_set(u->rxreg, u->rx[0].data);
    }
    if (u->ntx == 4)
        s |= UTXBF;
    if (!u->tsr_busy && u->ntx == 0)
        s |= TRMT;
    vmcu_reg_set(u->sta, s);
}

static void schedule(vmcu_uart_t *u)
{
    vmcu_time_t t = VMCU_NEVER;
    if (u->wcount)
        t = u->wire[u->whead].done;
    if (u->tsr_busy && u->tsr_done < t)
        t = u->tsr_done;
    vmcu_source_at(&u->src, t);
}

/* ------------------------------------------------------------------ receive */

static void rx_interrupt_point(vmcu_uart_t *u)
{
    unsigned sel = (vmcu_reg_get(u->sta) >> URXISEL_SHIFT) & 3u;
    if (sel < 2 || (sel == 2 && u->nrx == 3) || (sel == 3 && u->nrx == 4))
        vmcu_irq_raise(u->irq_rx);
}

static void receive(vmcu_uart_t *u, uint16_t data, int ferr, int perr)
{
    if (vmcu_reg_get(u->sta) & OERR)
        return; /* reception stays stopped until the firmware clears OERR */
    if (u->nrx == 4) {
        vmcu_reg_bits(u->sta, OERR, 1); /* the fifth byte is complete: overrun */
        return;
    }
    u->rx[u->nrx].data = data;
    u->rx[u->nrx].ferr = (uint8_t)ferr;
    u->rx[u->nrx].perr = (uint8_t)perr;
    u->nrx++;
    show(u);
    rx_interrupt_point(u);
}

static void wire_byte_done(vmcu_uart_t *u, const vmcu_wire_byte_t *w)
{
    uint16_t m = vmcu_reg_get(u->mode);
    if (!(m & UARTEN) || (m & LPBACK) || !on_wire_pins(u))
        return;
    unsigned pdsel = (m >> PDSEL_SHIFT) & 3u;
    int ferr = (w->flags & VMCU_RXF_FRAMING) != 0;
    int perr = (w->flags & VMCU_RXF_PARITY) && (pdsel == 1 || pdsel == 2);
    uint16_t data = w->byte;
    if (w->baud != 0) {
        /* Compare the sender's rate with ours: Fcy / (16 (BRG+1)). */
        uint64_t ours_x1000 = (uint64_t)vmcu_fcy * 1000u / bit_cycles(u);
        uint64_t theirs_x1000 = (uint64_t)w->baud * 1000u;
        uint64_t diff = ours_x1000 > theirs_x1000 ? ours_x1000 - theirs_x1000
                                                  : theirs_x1000 - ours_x1000;
        if (diff * 1000u > ours_x1000 * BAUD_TOLERANCE_PERMILLE)
            ferr = 1;
    }
    if (w->flags & VMCU_RXF_BREAK) {
        data = 0;
        ferr = 1;
    }
    receive(u, data, ferr, perr);
}

static void rx_pop(void *ctx, uint16_t addr)
{
    (void)addr;
    vmcu_uart_t *u = ctx;
    if (u->nrx == 0)
        return;
    memmove(&u->rx[0], &u->rx[1], (size_t)(u->nrx - 1) * sizeof u->rx[0]);
    u->nrx--;
    show(u);
}

int vmcu_uart_send(vmcu_uart_t *u, vmcu_time_t t, const uint8_t *bytes, const uint8_t *flags,
                   size_t n, uint32_t baud)
{
    if (t < vmcu_now || u->wcount + n > VMCU_UART_WIRE)
        return -1;
    __extension__ typedef unsigned __int128 u128;
    unsigned bits = frame_bits(u);
    uint64_t frame = baud ? (uint64_t)(((u128)bits * vmcu_fcy + baud - 1) / baud)
                          : bits * bit_cycles(u);
    vmcu_time_t start = t > u->wtail ? t : u->wtail;
    for (size_t i = 0; i < n; i++) {
        vmcu_wire_byte_t *w = &u->wire[(u->whead + u->wcount) % VMCU_UART_WIRE];
        w->start = start;
        w->done = start + frame;
        w->baud = baud;
        w->byte = bytes[i];
        w->flags = flags ? flags[i] : 0;
        start = w->done;
        u->wcount++;
    }
    u->wtail = start;
    schedule(u);
    return 0;
}

int vmcu_uart_wire_byte(vmcu_uart_t *u, vmcu_time_t start, vmcu_time_t done, uint8_t byte,
                        uint8_t flags, uint32_t baud)
{
    if (done < vmcu_now || done < u->wtail || u->wcount + 1 > VMCU_UART_WIRE)
        return -1;
    vmcu_wire_byte_t *w = &u->wire[(u->whead + u->wcount) % VMCU_UART_WIRE];
    w->start = start;
    w->done = done;
    w->baud = baud;
    w->byte = byte;
    w->flags = flags;
    u->wcount++;
    u->wtail = done;
    schedule(u);
    return 0;
}

/* ------------------------------------------------------------------ transmit */

static void tx_start(vmcu_uart_t *u)
{
    uint16_t s = vmcu_reg_get(u->sta);
    if (u->tsr_busy || u->ntx == 0 || !(s & UTXEN) || !(vmcu_reg_get(u->mode) & UARTEN))
        return;
    u->tsr = u->tx[0];
    memmove(&u->tx[0], &u->tx[1], (size_t)(u->ntx - 1) * sizeof u->tx[0]);
    u->ntx--;
    u->tsr_busy = 1;
    unsigned bits = frame_bits(u);
    u->tsr_done = vmcu_now + bits * bit_cycles(u);
    if (on_wire_pins(u) && !(vmcu_reg_get(u->mode) & LPBACK)) {
        vmcu_event_t ev = {.type = VMCU_EV_UART_SHIFT, .a = (uint8_t)u->unit,
                           .b = (uint8_t)u->tsr, .c = vmcu_reg_get(u->brg), .d = (uint16_t)bits,
                           .count = (uint32_t)(u->tsr_done - vmcu_now), .t = vmcu_now};
        vmcu_out(&ev);
    }
    show(u);
    if (!(s & UTXISEL) || u->ntx == 0)
        vmcu_irq_raise(u->irq_tx);
    schedule(u);
}

static void tx_done(vmcu_uart_t *u)
{
    u->tsr_busy = 0;
    uint16_t m = vmcu_reg_get(u->mode);
    if (m & LPBACK) {
        receive(u, u->tsr, 0, 0);
    } else if (on_wire_pins(u)) {
        vmcu_event_t ev = {.type = VMCU_EV_UART_TX, .a = (uint8_t)u->unit,
                           .b = (uint8_t)u->tsr, .t = vmcu_now};
        vmcu_out(&ev);
    }
    show(u);
    tx_start(u);
}

static void tx_abort(vmcu_uart_t *u)
{
    u->tsr_busy = 0;
    u->ntx = 0;
    show(u);
    schedule(u);
}

static void tx_strobe(void *ctx, uint16_t addr, uint16_t val)
{
    (void)addr;
    vmcu_uart_t *u = ctx;
    if (!(vmcu_reg_get(u->mode) & UARTEN) || u->ntx == 4)
        return; /* a write to a full FIFO is not accepted */
    u->tx[u->ntx++] = (uint16_t)(val & 0x1FFu);
    show(u);
    tx_start(u);
}

/* ------------------------------------------------------------------ events and registers */

static void fire(vmcu_source_t *s)
{
    vmcu_uart_t *u = (vmcu_uart_t *)s;
    while (u->wcount && u->wire[u->whead].done <= vmcu_now) {
        vmcu_wire_byte_t w = u->wire[u->whead];
        u->whead = (u->whead + 1) % VMCU_UART_WIRE;
        u->wcount--;
        wire_byte_done(u, &w);
    }
    if (u->tsr_busy && u->tsr_done <= vmcu_now)
        tx_done(u);
    schedule(u);
}

static void sta_refresh(void *ctx, uint16_t addr)
{
    (void)addr;
    vmcu_uart_t *u = ctx;
    int busy = u->wcount && u->wire[u->whead].start <= vmcu_now;
    vmcu_reg_bits(u->sta, RIDLE, !busy);
}

static void sta_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    vmcu_uart_t *u = ctx;
    if ((old & OERR) && !(val & OERR)) {
        u->nrx = 0; /* clearing OERR resets the receive buffer */
        show(u);
    }
    if (!(old & UTXEN) && (val & UTXEN)) {
        if (vmcu_reg_get(u->mode) & UARTEN)
            vmcu_irq_raise(u->irq_tx);
        tx_start(u);
        vmcu_pins_update();
    } else if ((old & UTXEN) && !(val & UTXEN)) {
        tx_abort(u);
        vmcu_pins_update();
    }
}

static void mode_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    vmcu_uart_t *u = ctx;
    if ((old & UARTEN) && !(val & UARTEN)) {
        /* Disabled: buffers and status are reset. */
        u->nrx = 0;
        vmcu_reg_bits(u->sta, OERR, 0);
        tx_abort(u);
    } else if (!(old & UARTEN) && (val & UARTEN) && (vmcu_reg_get(u->sta) & UTXEN)) {
        vmcu_irq_raise(u->irq_tx);
        tx_start(u);
    }
    vmcu_pins_update();
}

static int tx_pin_owner(void *ctx, vmcu_pin_t *pin)
{
    vmcu_uart_t *u = ctx;
    uint16_t m = vmcu_reg_get(u->mode);
    if (!(m & UARTEN) || !(vmcu_reg_get(u->sta) & UTXEN))
        return -1;
    vmcu_pin_t *mine = (m & ALTIO) ? u->alt_tx_pin : u->tx_pin;
    return pin == mine ? VMCU_OUT_DRIVEN : -1;
}

/* The chip's part: FIFOs and the shift register (bytes still on the wire keep coming). */
static void uart_reset(void *ctx)
{
    vmcu_uart_t *u = ctx;
    u->nrx = 0;
    u->ntx = 0;
    u->tsr_busy = 0;
    schedule(u);
}

/* The world's part: the wire. */
static void uart_power_on(void *ctx)
{
    vmcu_uart_t *u = ctx;
    u->whead = u->wcount = 0;
    u->wtail = 0;
    schedule(u);
}

void vmcu_uart_attach(vmcu_uart_t *u, int unit, const uint16_t regs[5], const char *irq_rx,
                      const char *irq_tx, vmcu_pin_t *tx_pin, vmcu_pin_t *alt_tx_pin,
                      int wired_alt)
{
    static const char *const names[] = {"UART1", "UART2"};
    u->src.name = names[(unit - 1) & 1];
    u->src.fire = fire;
    u->unit = unit;
    u->mode = regs[0];
    u->sta = regs[1];
    u->txreg = regs[2];
    u->rxreg = regs[3];
    u->brg = regs[4];
    u->irq_rx = vmcu_irq_find(irq_rx);
    u->irq_tx = vmcu_irq_find(irq_tx);
    u->tx_pin = tx_pin;
    u->alt_tx_pin = alt_tx_pin;
    u->wired_alt = wired_alt;
    if (u->wire == NULL)
        u->wire = calloc(VMCU_UART_WIRE, sizeof *u->wire);
    if (u->wire == NULL) {
        fprintf(stderr, "vmcu: out of memory for the UART wire\n");
        exit(VMCU_EXIT_USAGE);
    }
    vmcu_source_add(&u->src);
    vmcu_reg_hooks_t hm = {.ctx = u, .write = mode_write};
    vmcu_reg_hooks_t hs = {.ctx = u, .refresh = sta_refresh, .write = sta_write};
    vmcu_reg_hooks_t ht = {.ctx = u, .strobe = tx_strobe};
    vmcu_reg_hooks_t hr = {.ctx = u, .pop = rx_pop};
    vmcu_reg_hook(u->mode, &hm);
    vmcu_reg_hook(u->sta, &hs);
    vmcu_reg_hook(u->txreg, &ht);
    vmcu_reg_hook(u->rxreg, &hr);
    for (int i = 0; i < 2; i++) {
        vmcu_pin_t *p = i ? alt_tx_pin : tx_pin;
        if (p != NULL) {
            p->owner = tx_pin_owner;
            p->owner_ctx = u;
        }
    }
    u->src.world = 1; /* the wire's bytes survive a device reset (uart_reset) */
    vmcu_on_reset(uart_reset, u);
    vmcu_on_power_on(uart_power_on, u);
}
