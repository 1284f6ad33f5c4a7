/*
 * The peripheral models of the dsPIC30F family. Each is an instance struct a device file
 * (dev_*.c) creates and attaches to register addresses, interrupt vectors and pins, so every
 * device (the dsPIC30F4012, the dsPIC30F3013 with UART2, OC and I2C) reuses the same models
 * with its own addresses. No model includes a device header.
 */
#ifndef VMCU_PERIPH_H
#define VMCU_PERIPH_H

#include "vmcu.h"

/* ------------------------------------------------------------------ timers (TMR1..TMR3) */

#define VMCU_TIMER_LISTENERS 2
#define VMCU_TIMER_CAPTURES 4 /* input-capture channels on one time base */

typedef struct vmcu_timer {
    vmcu_source_t src; /* period-match events (only while TxIF is clear) */
    uint16_t tmr, pr, con;
    int irq;
    int running;
    uint32_t ps;
    vmcu_time_t t_base;  /* time of the last tick counted into tmr_base */
    uint16_t tmr_base;
    int warned_t32;
    /* Models whose timing follows this time base (output compare): told after TMRx, PRx or
     * TxCON changed. */
    void (*listen[VMCU_TIMER_LISTENERS])(void *ctx);
    void *listen_ctx[VMCU_TIMER_LISTENERS];
    uint8_t nlisten;
    /* Models that read the count at past instants (input capture, computed lazily): told
     * before TMRx, PRx or TxCON change, to catch up with the old settings. */
    void (*before[VMCU_TIMER_CAPTURES])(void *ctx);
    void *before_ctx[VMCU_TIMER_CAPTURES];
    uint8_t nbefore;
} vmcu_timer_t;

/* Attach a timer to its TMRx/PRx/TxCON registers and interrupt source. */
void vmcu_timer_attach(vmcu_timer_t *t, const char *name, uint16_t tmr, uint16_t pr,
                       uint16_t con, const char *irq);
/* TMRx at time `at` (>= the last register change). */
uint16_t vmcu_timer_value(const vmcu_timer_t *t, vmcu_time_t at);
/* The first time after `after` at which TMRx becomes v (a compare match), VMCU_NEVER if it
 * never does with the current settings. */
vmcu_time_t vmcu_timer_next_match(const vmcu_timer_t *t, uint16_t v, vmcu_time_t after);
/* Call fn(ctx) after every change of the timer's settings or count. */
void vmcu_timer_listen(vmcu_timer_t *t, void (*fn)(void *ctx), void *ctx);
/* Call fn(ctx) just before every change of the timer's settings or count. */
void vmcu_timer_listen_before(vmcu_timer_t *t, void (*fn)(void *ctx), void *ctx);

/* ------------------------------------------------------------------ input capture */

typedef struct vmcu_icap {
    vmcu_source_t src; /* the next capture that interrupts (the others are computed lazily) */
    vmcu_time_t edge_t; /* the time of the next capturing edge, next_k */
    uint16_t buf, con;
    int irq;
    vmcu_timer_t *tmr2, *tmr3;
    vmcu_pin_t *pin;
    uint16_t fifo[4];
    uint8_t n;
    uint8_t presc;   /* edges towards the next capture in /4 and /16 modes */
    uint8_t ici_n;   /* captures towards the next interrupt */
    uint8_t blocked; /* overflowed: nothing is captured until the FIFO is read empty */
    uint32_t k_done; /* edges of the current encoder segment already looked at */
    uint32_t next_k; /* the next capturing edge (at edge_t), UINT32_MAX if none */
    /* Capturing edges are `step` apart (4: one kind of edge of the pin; 2: both); their
     * times t0 + ceil(k * dur / n) follow by adding dq, dr to the quotient q and remainder r
     * of k * dur + n - 1 (inc = 0: the segment is too long for that, divide). */
    uint32_t step;
    int inc;
    uint64_t q, r, dq, dr;
} vmcu_icap_t;

/* Attach an input-capture channel to its registers, interrupt, input pin and time bases. */
void vmcu_icap_attach(vmcu_icap_t *ic, const char *name, uint16_t buf, uint16_t con,
                      const char *irq, vmcu_pin_t *pin, vmcu_timer_t *tmr2, vmcu_timer_t *tmr3);
/* Call once the board has wired its encoder to the pin. */
void vmcu_icap_wired(vmcu_icap_t *ic);

/* ------------------------------------------------------------------ QEI */

typedef struct vmcu_qei {
    vmcu_source_t src; /* the next position-counter rollover (MAXCNT modes, QEIIF clear) */
    uint16_t con, dflt, pos, max;
    int irq;
    vmcu_pin_t *qea, *qeb;
    vmcu_encoder_t *enc;
    int64_t ph_base; /* encoder phase already counted into POSCNT */
    vmcu_time_t advanced_at; /* POSCNT is up to date at this time */
    int warned_timer;
} vmcu_qei_t;

/* Attach the QEI to its registers, interrupt and QEA/QEB pins. */
void vmcu_qei_attach(vmcu_qei_t *q, uint16_t con, uint16_t dflt, uint16_t pos, uint16_t max,
                     const char *irq, vmcu_pin_t *qea, vmcu_pin_t *qeb);
/* Call once the board has wired its encoder to QEA/QEB. */
void vmcu_qei_wired(vmcu_qei_t *q);

/* ------------------------------------------------------------------ 10-bit ADC */

typedef struct vmcu_adc {
    vmcu_source_t src;
    uint16_t buf0, con1, con2, con3, chs, pcfg, cssl;
    int irq;
    /* Continuous mode (ASAM=1, SSRC=111): conversions k = 0, 1, ... complete at
     * t_start + ceil((k + 1) * cycle2 / 2); only the interrupting ones are events. */
    int continuous;
    vmcu_time_t t_start;
    uint64_t cycle2;     /* (SAMC + 12) TAD, in half instruction cycles */
    uint64_t done_k;     /* conversions already stored */
    int64_t inflight_k;  /* a conversion sampled before an input change, or -1 */
    uint16_t inflight_v;
    /* Manual modes. */
    int state;           /* 0 idle, 1 sampling, 2 converting */
    vmcu_time_t t_conv;  /* end of the running conversion / start of the auto conversion */
    uint16_t conv_v;
    uint32_t seq_pos;    /* conversions in the current SMPI sequence (manual modes) */
    uint32_t seq_no;     /* completed sequences (BUFM alternation, manual modes) */
    int warned_ssrc;
    /* Continuous mode: conversions completed by memo_now (the firmware reads 16 buffers at
     * one instant), and the last conversion's inputs and code (they rarely change). */
    vmcu_time_t memo_now;
    uint64_t memo_k;
    int64_t memo_vin, memo_vneg, memo_span;
    int64_t memo_code;
} vmcu_adc_t;

/* Attach the ADC to ADCBUF0 (the 16 buffers follow), ADCON1..3, ADCHS, ADPCFG, ADCSSL. */
void vmcu_adc_attach(vmcu_adc_t *a, uint16_t buf0, uint16_t con1, uint16_t con2, uint16_t con3,
                     uint16_t chs, uint16_t pcfg, uint16_t cssl, const char *irq);

/* ------------------------------------------------------------------ motor-control PWM */

#define VMCU_PWM_CH 3

typedef struct vmcu_mcpwm {
    vmcu_source_t src;
    uint16_t ptcon, ptmr, ptper, sevtcmp, pwmcon1, pwmcon2, dtcon1, fltacon, ovdcon;
    uint16_t pdc[VMCU_PWM_CH];
    int irq;
    int running;
    uint32_t ps;
    vmcu_time_t t_base; /* a period start */
    int update_pending;
    uint16_t pdc_eff[VMCU_PWM_CH];
    uint16_t ptper_eff;
    uint32_t periods;   /* towards the PTOPS postscaler */
    struct {
        uint16_t pdc, ptper;
        uint8_t flags;
    } last[VMCU_PWM_CH];
    vmcu_pin_t *pin_h[VMCU_PWM_CH], *pin_l[VMCU_PWM_CH];
} vmcu_mcpwm_t;

/* Attach the PWM: regs = PTCON PTMR PTPER SEVTCMP PWMCON1 PWMCON2 DTCON1 FLTACON OVDCON. */
void vmcu_mcpwm_attach(vmcu_mcpwm_t *p, const uint16_t regs[9], const uint16_t pdc[3],
                       const char *irq, vmcu_pin_t *const pin_h[3], vmcu_pin_t *const pin_l[3]);

/* PWM report flags. */
enum {
    VMCU_PWMF_PTEN = 1,
    VMCU_PWMF_PENH = 2,
    VMCU_PWMF_PENL = 4,
    VMCU_PWMF_OVRH = 8,  /* output override active on the H pin */
    VMCU_PWMF_OVRL = 16,
    VMCU_PWMF_UPDOWN = 32
};

/* ------------------------------------------------------------------ UART */

#define VMCU_UART_WIRE 65536u

typedef struct {
    vmcu_time_t done; /* stop bit complete */
    vmcu_time_t start;
    uint32_t baud;    /* sender's rate; 0: the receiver's own */
    uint8_t byte, flags;
} vmcu_wire_byte_t;

typedef struct vmcu_uart {
    vmcu_source_t src;
    int unit;
    uint16_t mode, sta, txreg, rxreg, brg;
    int irq_rx, irq_tx;
    vmcu_pin_t *tx_pin, *alt_tx_pin; /* UxTX, UxATX (NULL if the device has none) */
    int wired_alt;                   /* the board's RX/TX wire is on the alternate pins */
    struct {
        uint16_t data;
        uint8_t ferr, perr;
    } rx[4];
    uint8_t nrx;
    uint16_t tx[4];
    uint8_t ntx;
    int tsr_busy;
    uint16_t tsr;
    vmcu_time_t tsr_done;
    vmcu_wire_byte_t *wire; /* ring of bytes on the RX line */
    uint32_t whead, wcount;
    vmcu_time_t wtail;
} vmcu_uart_t;

/* Attach a UART: regs = UxMODE UxSTA UxTXREG UxRXREG UxBRG; its TX pins (normal, ALT). */
void vmcu_uart_attach(vmcu_uart_t *u, int unit, const uint16_t regs[5], const char *irq_rx,
                      const char *irq_tx, vmcu_pin_t *tx_pin, vmcu_pin_t *alt_tx_pin,
                      int wired_alt);

/* ------------------------------------------------------------------ output compare */

typedef struct vmcu_oc {
    vmcu_source_t src; /* compare matches; in PWM mode only a pending duty reload */
    int unit;
    uint16_t rs, r, con;
    int irq;
    vmcu_timer_t *tmr2, *tmr3;
    vmcu_pin_t *pin;
    uint8_t mode;      /* OCM as the model last applied it */
    uint8_t level;     /* the pin's level when it is not a running waveform */
    uint8_t stage;     /* dual compare: 0 waiting for OCxR, 1 for OCxRS; single: 2 done */
    int8_t state;      /* VMCU_OUT_* the pin shows */
    int warned_fault;
    struct {           /* the PWM waveform last reported (VMCU_EV_OC) */
        int8_t state;
        uint16_t r, pr;
        uint32_t period;
    } last;
} vmcu_oc_t;

/* Attach an output-compare channel to OCxRS/OCxR/OCxCON, its interrupt, its pin and the two
 * time bases OCTSEL chooses from. */
void vmcu_oc_attach(vmcu_oc_t *oc, int unit, uint16_t rs, uint16_t r, uint16_t con,
                    const char *irq, vmcu_pin_t *pin, vmcu_timer_t *tmr2, vmcu_timer_t *tmr3);

/* ------------------------------------------------------------------ I2C slave */

#define VMCU_I2C_QUEUE 32u   /* transactions the harness's master may have queued */
#define VMCU_I2C_POOL 8192u  /* their write bytes */
#define VMCU_I2C_MAX 4096u   /* bytes written or read by one transaction */

typedef struct {
    vmcu_time_t t;
    uint32_t off;    /* first write byte in the pool */
    uint16_t nw, nr;
    uint8_t addr;
} vmcu_i2c_xfer_t;

typedef struct vmcu_i2c {
    vmcu_source_t src; /* the next step of the bus master */
    uint16_t rcv, trn, brg, con, stat, add;
    int irq_slave;
    vmcu_i2c_xfer_t q[VMCU_I2C_QUEUE];
    uint32_t qhead, qcount;
    uint8_t pool[VMCU_I2C_POOL];
    uint32_t pool_head, pool_used;
    /* The transaction on the bus (q[qhead] while busy). */
    int busy;
    int step;            /* what happens at src.next */
    int resume;          /* what the master does once a held clock is released */
    vmcu_time_t free_at; /* the bus is free again (after a STOP) */
    uint8_t read_phase;  /* the address on the bus is address+R */
    vmcu_time_t seg_t;   /* the bus clock's origin since the last start or clock release */
    uint32_t seg_bits;   /* bit times from seg_t to the step at src.next */
    uint16_t widx, ridx, wacked;
    uint8_t byte;        /* on the wire */
    uint8_t reading;     /* the byte goes from the slave to the master */
    uint8_t is_addr;
    uint8_t ack;
    uint8_t flags;       /* VMCU_I2CF_* so far */
    uint8_t slave_irq;   /* the slave interrupts at this byte's acknowledge clock */
    uint8_t addressed;   /* 0 no, 1 receiving (master writes), 2 transmitting */
    uint8_t holding;     /* the slave holds SCL low (SCLREL clear) */
    uint8_t shifting;    /* a slave byte is being shifted out (I2CTRN busy) */
    int warned_10bit;
} vmcu_i2c_t;

/* Attach the I2C module (slave side) to I2CRCV I2CTRN I2CBRG I2CCON I2CSTAT I2CADD. */
void vmcu_i2c_attach(vmcu_i2c_t *i, const uint16_t regs[6], const char *irq_slave);
/* The harness's bus master: from t, START, address+W and the nw bytes, then (nr > 0) a
 * repeated START, address+R and nr bytes read, STOP, at 100 kHz (after the previous
 * transaction). nw == 0 && nr > 0 is a plain read. 0, or -1 if in the past or full. */
int vmcu_i2c_master(vmcu_i2c_t *i, vmcu_time_t t, uint8_t addr7, const uint8_t *wbytes,
                    size_t nw, size_t nr);

/* ------------------------------------------------------------------ INTx, CN */

typedef struct {
    int irq;
    uint16_t intcon2;
    uint8_t ep_bit;
    vmcu_pin_t *pin;
} vmcu_extint_t;

/* Attach INTx to its pin and its INTxEP bit in INTCON2. */
void vmcu_extint_attach(vmcu_extint_t *e, const char *irq, uint16_t intcon2, uint8_t ep_bit,
                        vmcu_pin_t *pin);

typedef struct {
    int irq;
    uint16_t cnen;
} vmcu_cnotify_t;

/* Watch every pin with a CN number. */
void vmcu_cnotify_attach(vmcu_cnotify_t *c, const char *irq, uint16_t cnen,
                         vmcu_pin_t *const *pins, size_t npins);

#endif /* VMCU_PERIPH_H */
