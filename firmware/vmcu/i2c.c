/*
 * The I2C module as a slave (FRM section 21, 7-bit addressing), and the bus master the
 * harness drives it with (the main board of the robot, LINK_I2C in docs/vmcu.md).
 *
 * Slave: after a START (S set, P clear) the address byte is compared with I2CADD<6:0> (or
 * 0x00 with GCEN, GCSTAT). A match is acknowledged and, like every byte the slave receives,
 * loaded into I2CRCV with RBF set; D_A = 0 and R_W give the direction; SI2CIF is set at the
 * falling edge of the ninth clock. A byte that arrives while RBF (or I2COV) is still set is
 * not acknowledged and sets I2COV (RBF set: not loaded either), SI2CIF all the same. Reading
 * I2CRCV clears RBF. With STREN = 1 the slave holds SCL low after a received byte while RBF
 * is set (or software cleared SCLREL): SCLREL goes to 0 and the master waits until software
 * sets it. After address+R the slave always holds SCL (SCLREL cleared) until software has
 * loaded I2CTRN (TBF) and set SCLREL; the byte is shifted out (TBF clears after its eighth
 * bit), the master's acknowledge lands in ACKSTAT, D_A = 1, SI2CIF, and an ACK holds the clock
 * again for the next byte. With STREN = 0 software can only set SCLREL. A STOP sets P and
 * clears S and GCSTAT. Not modelled: 10-bit addresses (A10M; nothing matches), master mode
 * (SEN/RSEN/PEN/RCEN/ACKEN), slew control, bus collisions. SCL/SDA are not pins here: the
 * harness is the bus.
 *
 * Master: a queued transaction is played at 100 kHz (10 us per bit): START, then bytes of
 * 9 bit times (8 data, 1 acknowledge), a repeated START before address+R, and a STOP one bit
 * after the last acknowledge. It stops at the first NACK. A held clock delays it: the next
 * byte starts when SCLREL is set. Bytes it reads and its STOP are VMCU_EV_I2C outputs.
 */
#include <stdio.h>
#include <string.h>

#include "periph.h"

/* I2CCON */
#define I2CEN 0x8000u
#define SCLREL 0x1000u
#define A10M 0x0400u
#define GCEN 0x0080u
#define STREN 0x0040u
#define MASTER_BITS 0x001Fu /* SEN RSEN PEN RCEN ACKEN */
/* I2CSTAT */
#define ACKSTAT 0x8000u
#define GCSTAT 0x0200u
#define IWCOL 0x0080u
#define I2COV 0x0040u
#define D_A 0x0020u
#define P_BIT 0x0010u
#define S_BIT 0x0008u
#define R_W 0x0004u
#define RBF 0x0002u
#define TBF 0x0001u

#define BUS_HZ 100000u

enum { ST_START = 1, ST_BITS, ST_ACK, ST_STOP, ST_WAIT };
/* What the master does after an acknowledge. */
enum { GO_WRITE = 1, GO_READ, GO_RESTART, GO_STOP };

static int warned_master;

static int enabled(const vmcu_i2c_t *i)
{
    return (vmcu_reg_get(i->con) & I2CEN) != 0;
}

static void stat_bits(const vmcu_i2c_t *i, uint16_t mask, int on)
{
    vmcu_reg_bits(i->stat, mask, on);
}

/* The time of bit position `bits` of the current clock segment: ceil(bits Fcy / 100 kHz). */
static vmcu_time_t at_bits(const vmcu_i2c_t *i, uint32_t bits)
{
    return i->seg_t + ((uint64_t)bits * vmcu_fcy + BUS_HZ - 1u) / BUS_HZ;
}

static void schedule(vmcu_i2c_t *i)
{
    vmcu_source_at(&i->src,
                   (i->busy && i->step != ST_WAIT) ? at_bits(i, i->seg_bits) : VMCU_NEVER);
}

static void begin(vmcu_i2c_t *i)
{
    const vmcu_i2c_xfer_t *x = &i->q[i->qhead];
    i->busy = 1;
    i->seg_t = x->t > i->free_at ? x->t : i->free_at;
    i->seg_bits = 0;
    i->widx = i->ridx = i->wacked = 0;
    i->flags = 0;
    i->read_phase = x->nw == 0 && x->nr > 0;
    i->step = ST_START;
    schedule(i);
}

/* ------------------------------------------------------------------ slave */

/* A received byte goes to I2CRCV unless RBF is set; it is acknowledged only if neither RBF
 * nor I2COV was set (the FRM's table of received-byte actions). */
static int slave_store(vmcu_i2c_t *i, uint8_t byte)
{
    uint16_t st = vmcu_reg_get(i->stat);
    if (st & RBF) {
        stat_bits(i, I2COV, 1);
        return 0;
    }
    vmcu_reg_set(i->rcv, byte);
    stat_bits(i, RBF, 1);
    return !(st & I2COV);
}

/* The eighth bit of a byte from the master: does the slave take it, and acknowledge? */
static void slave_receive(vmcu_i2c_t *i)
{
    i->ack = 0;
    i->slave_irq = 0;
    if (!enabled(i))
        return;
    uint16_t con = vmcu_reg_get(i->con);
    if (i->is_addr) {
        if (con & A10M) {
            if (!i->warned_10bit)
                fprintf(stderr, "vmcu: I2C: 10-bit addressing (A10M) is not modelled\n");
            i->warned_10bit = 1;
            return;
        }
        int rw = i->byte & 1u;
        int gc = (con & GCEN) && i->byte == 0x00;
        if (!gc && (i->byte >> 1) != (vmcu_reg_get(i->add) & 0x7Fu))
            return;
        stat_bits(i, D_A, 0);
        stat_bits(i, R_W, rw);
        if (gc)
            stat_bits(i, GCSTAT, 1);
        i->ack = (uint8_t)slave_store(i, i->byte);
        i->slave_irq = 1;
        i->addressed = i->ack ? (uint8_t)(rw ? 2 : 1) : 0;
    } else if (i->addressed == 1) {
        stat_bits(i, D_A, 1);
        i->ack = (uint8_t)slave_store(i, i->byte);
        i->slave_irq = 1;
    }
}

/* Hardware clears SCLREL: SCL is held low until software sets it. */
static void hold(vmcu_i2c_t *i)
{
    vmcu_reg_bits(i->con, SCLREL, 0);
    i->holding = 1;
}

/* ------------------------------------------------------------------ master */

static void go(vmcu_i2c_t *i, int what)
{
    const vmcu_i2c_xfer_t *x = &i->q[i->qhead];
    switch (what) {
    case GO_WRITE:
        i->byte = i->pool[(x->off + i->widx) % VMCU_I2C_POOL];
        i->is_addr = 0;
        i->reading = 0;
        i->seg_bits += 8;
        i->step = ST_BITS;
        break;
    case GO_READ:
        /* The slave shifts out what I2CTRN holds when the clock runs again. */
        i->byte = (uint8_t)vmcu_reg_get(i->trn);
        i->shifting = 1;
        i->is_addr = 0;
        i->reading = 1;
        i->seg_bits += 8;
        i->step = ST_BITS;
        break;
    case GO_RESTART:
        i->read_phase = 1;
        i->seg_bits += 1;
        i->step = ST_START;
        break;
    default:
        i->seg_bits += 1;
        i->step = ST_STOP;
        break;
    }
}

static void stop(vmcu_i2c_t *i)
{
    const vmcu_i2c_xfer_t *x = &i->q[i->qhead];
    if (enabled(i)) {
        stat_bits(i, P_BIT, 1);
        stat_bits(i, S_BIT | GCSTAT, 0);
    }
    i->addressed = 0;
    i->holding = 0;
    i->shifting = 0;
    vmcu_event_t ev = {.type = VMCU_EV_I2C, .a = x->addr, .c = i->wacked,
                       .d = (uint16_t)(i->flags | VMCU_I2CF_STOP),
                       .count = (uint32_t)i->wacked + i->ridx, .t = vmcu_now, .name = "I2C"};
    vmcu_out(&ev);
    i->pool_head = (i->pool_head + x->nw) % VMCU_I2C_POOL;
    i->pool_used -= x->nw;
    i->qhead = (i->qhead + 1) % VMCU_I2C_QUEUE;
    i->qcount--;
    i->busy = 0;
    i->free_at = at_bits(i, i->seg_bits + 1); /* bus free time before the next START */
    if (i->qcount)
        begin(i);
    else
        schedule(i);
}

/* The falling edge of the acknowledge clock: interrupts, holds and the master's next move. */
static void acknowledge(vmcu_i2c_t *i)
{
    const vmcu_i2c_xfer_t *x = &i->q[i->qhead];
    int next;
    if (i->reading) {
        int last = !i->ack, slave = i->addressed == 2;
        if (slave) {
            stat_bits(i, ACKSTAT, last);
            stat_bits(i, D_A, 1);
            vmcu_irq_raise(i->irq_slave);
        }
        vmcu_event_t ev = {.type = VMCU_EV_I2C, .a = x->addr, .b = i->byte, .c = i->ridx,
                           .d = last ? VMCU_I2CF_LAST : 0, .t = vmcu_now, .name = "I2C"};
        vmcu_out(&ev);
        i->ridx++;
        if (last) {
            i->addressed = 0; /* the master is done with this slave */
            next = GO_STOP;
        } else {
            if (slave)
                hold(i);
            next = GO_READ;
        }
    } else {
        if (i->slave_irq)
            vmcu_irq_raise(i->irq_slave);
        uint16_t con = vmcu_reg_get(i->con);
        if (i->ack && i->is_addr && i->addressed == 2)
            hold(i); /* the beginning of a slave transmission */
        else if (i->slave_irq && i->addressed == 1 && (con & STREN) &&
                 ((vmcu_reg_get(i->stat) & RBF) || !(con & SCLREL)))
            hold(i); /* clock stretch after a reception */
        if (!i->ack) {
            i->flags |= i->is_addr ? VMCU_I2CF_NACK_ADDR : VMCU_I2CF_NACK_DATA;
            next = GO_STOP;
        } else if (i->is_addr && i->read_phase) {
            next = GO_READ;
        } else {
            if (!i->is_addr) {
                i->wacked++;
                i->widx++;
            }
            next = i->widx < x->nw ? GO_WRITE : x->nr > 0 ? GO_RESTART : GO_STOP;
        }
    }
    if (i->holding) {
        i->step = ST_WAIT;
        i->resume = next;
    } else {
        go(i, next);
    }
}

static void step(vmcu_i2c_t *i)
{
    const vmcu_i2c_xfer_t *x = &i->q[i->qhead];
    switch (i->step) {
    case ST_START:
        if (enabled(i)) {
            stat_bits(i, S_BIT, 1);
            stat_bits(i, P_BIT, 0);
        }
        i->addressed = 0;
        i->byte = (uint8_t)((x->addr << 1) | i->read_phase);
        i->is_addr = 1;
        i->reading = 0;
        i->seg_bits += 1 + 8; /* the START, then the address bits */
        i->step = ST_BITS;
        break;
    case ST_BITS:
        if (i->reading) {
            i->shifting = 0;
            stat_bits(i, TBF, 0);
            i->ack = i->ridx + 1u < x->nr; /* the master ACKs all but the last byte */
        } else {
            slave_receive(i);
        }
        i->seg_bits += 1;
        i->step = ST_ACK;
        break;
    case ST_ACK:
        acknowledge(i);
        break;
    case ST_STOP:
        stop(i);
        return; /* stop() scheduled the next transaction, if any */
    default:
        break;
    }
    schedule(i);
}

static void fire(vmcu_source_t *s)
{
    vmcu_i2c_t *i = (vmcu_i2c_t *)s;
    while (i->src.next <= vmcu_now)
        step(i);
}

/* Software (or disabling the module) let the clock go: the master goes on from now. */
static void release(vmcu_i2c_t *i)
{
    i->holding = 0;
    if (i->busy && i->step == ST_WAIT) {
        i->seg_t = vmcu_now;
        i->seg_bits = 0;
        go(i, i->resume);
        schedule(i);
    }
}

int vmcu_i2c_master(vmcu_i2c_t *i, vmcu_time_t t, uint8_t addr7, const uint8_t *wbytes,
                    size_t nw, size_t nr)
{
    if (t < vmcu_now || addr7 > 0x7Fu || nw > VMCU_I2C_MAX || nr > VMCU_I2C_MAX ||
        i->qcount == VMCU_I2C_QUEUE || i->pool_used + nw > VMCU_I2C_POOL)
        return -1;
    vmcu_i2c_xfer_t *x = &i->q[(i->qhead + i->qcount) % VMCU_I2C_QUEUE];
    x->t = t;
    x->addr = addr7;
    x->nw = (uint16_t)nw;
    x->nr = (uint16_t)nr;
    x->off = (i->pool_head + i->pool_used) % VMCU_I2C_POOL;
    for (size_t k = 0; k < nw; k++)
        i->pool[(x->off + k) % VMCU_I2C_POOL] = wbytes[k];
    i->pool_used += (uint32_t)nw;
    i->qcount++;
    if (!i->busy)
        begin(i);
    return 0;
}

/* ------------------------------------------------------------------ registers */

static void rcv_pop(void *ctx, uint16_t addr)
{
    (void)addr;
    stat_bits(ctx, RBF, 0);
}

static void trn_strobe(void *ctx, uint16_t addr, uint16_t val)
{
    (void)addr;
    vmcu_i2c_t *i = ctx;
    if (i->shifting) {
        stat_bits(i, IWCOL, 1); /* the transmitter is busy: the write is lost */
        return;
    }
    vmcu_reg_set(i->trn, (uint16_t)(val & 0xFFu));
    stat_bits(i, TBF, 1);
}

static void con_write(void *ctx, uint16_t addr, uint16_t old, uint16_t val)
{
    (void)addr;
    vmcu_i2c_t *i = ctx;
    if (!(val & STREN) && (old & SCLREL) && !(val & SCLREL)) {
        vmcu_reg_bits(i->con, SCLREL, 1); /* STREN = 0: software may only set SCLREL */
        val |= SCLREL;
    }
    if ((val & MASTER_BITS) && !warned_master) {
        fprintf(stderr, "vmcu: I2C: master mode (SEN/RSEN/PEN/RCEN/ACKEN) is not modelled\n");
        warned_master = 1;
    }
    if ((old & I2CEN) && !(val & I2CEN)) {
        i->addressed = 0; /* off: the pins are the port's, nothing is held */
        i->shifting = 0;
        release(i);
    } else if (i->holding && (val & SCLREL) && !(old & SCLREL)) {
        release(i);
    }
}

static void i2c_reset(void *ctx)
{
    vmcu_i2c_t *i = ctx;
    i->qhead = i->qcount = 0;
    i->pool_head = i->pool_used = 0;
    i->busy = 0;
    i->step = 0;
    i->addressed = i->holding = i->shifting = 0;
    i->free_at = 0;
    vmcu_source_at(&i->src, VMCU_NEVER);
}

void vmcu_i2c_attach(vmcu_i2c_t *i, const uint16_t regs[6], const char *irq_slave)
{
    i->src.name = "I2C";
    i->src.fire = fire;
    i->rcv = regs[0];
    i->trn = regs[1];
    i->brg = regs[2];
    i->con = regs[3];
    i->stat = regs[4];
    i->add = regs[5];
    i->irq_slave = vmcu_irq_find(irq_slave);
    vmcu_source_add(&i->src);
    vmcu_reg_hooks_t hr = {.ctx = i, .pop = rcv_pop};
    vmcu_reg_hooks_t ht = {.ctx = i, .strobe = trn_strobe};
    vmcu_reg_hooks_t hc = {.ctx = i, .write = con_write};
    vmcu_reg_hook(i->rcv, &hr);
    vmcu_reg_hook(i->trn, &ht);
    vmcu_reg_hook(i->con, &hc);
    vmcu_on_reset(i2c_reset, i);
}
