/*
 * The virtual dsPIC30F's internal interface: virtual time and event sources, the SFR file and
 * its hooks, the interrupt controller, pins, the output log, and the device/board
 * descriptions that assemble a particular MCU on a particular board. Firmware never includes
 * this file (it sees only include/xc.h); the core, the peripheral models, the board files,
 * the control link and the C tests do.
 */
#ifndef VMCU_H
#define VMCU_H

#include <stddef.h>
#include <stdint.h>

/* ------------------------------------------------------------------ time */

/* Virtual time in instruction cycles (Tcy) since reset. */
typedef uint64_t vmcu_time_t;
#define VMCU_NEVER UINT64_MAX

/* What the point compiler's inline code reaches PC-relatively (tools/points.py): bound
 * inside the node, never exported. */
#define VMCU_LOCAL __attribute__((visibility("hidden")))

/* Instruction clock in Hz (default from the board; --fcy overrides). */
extern uint32_t vmcu_fcy;
/* The current virtual time. Moves inside Idle() and, in the timed mode, at the firmware's
 * timing points (timing.c). */
extern VMCU_LOCAL vmcu_time_t vmcu_now;

/* floor(cycles * 1e9 / Fcy). */
uint64_t vmcu_cycles_to_ns(vmcu_time_t cycles);
/* ceil(ns * Fcy / 1e9): the cycle at which an input given in ns takes effect. */
vmcu_time_t vmcu_ns_to_cycles(uint64_t ns);
/* floor(ns * Fcy / 1e9): the last cycle at or before ns (a run's horizon). */
vmcu_time_t vmcu_ns_to_cycles_floor(uint64_t ns);

/* A model with timed behaviour: `next` is the time of its next event (VMCU_NEVER if none),
 * set with vmcu_source_at(); fire() handles everything due at vmcu_now and sets it again. */
typedef struct vmcu_source {
    const char *name;
    vmcu_time_t next; /* read it freely; write it with vmcu_source_at() */
    uint8_t order;    /* registration order: first wins a tie */
    uint8_t slot;     /* its place in the scheduler's queue */
    void (*fire)(struct vmcu_source *src);
    /* 1 if fire() changes nothing but the model's own state, registers and interrupt flags
     * (no hook runs, no other source's `next` moves): the scheduler may then fire it again
     * without looking at everything else, while no interrupt flag changes. */
    uint8_t local;
    /* 1 if the source is the world outside the chip (timed inputs, encoder motion, bytes on
     * a UART wire): a device reset leaves its events in place. */
    uint8_t world;
} vmcu_source_t;

/* Add a source to the scheduler (at build time; fired in registration order at a tie). */
void vmcu_source_add(vmcu_source_t *src);
/* The source's next event is at t (VMCU_NEVER: none): the scheduler's queue is kept in
 * order, and a timing point looks again if t is earlier than its deadline. */
void vmcu_source_at(vmcu_source_t *src, vmcu_time_t t);

/* ------------------------------------------------------------------ SFR file */

#define VMCU_SFR_WORDS 1024u /* 0x0000..0x07FF, the dsPIC30F SFR space */

enum vmcu_reg_kind { VMCU_REG_PLAIN = 0, VMCU_REG_POP, VMCU_REG_STROBE };

/* A register as the generated device tables describe it. */
typedef struct {
    const char *name;
    uint16_t addr;
    uint16_t reset;
    uint16_t wmask; /* bits the firmware may change */
    uint16_t cmask; /* of those, bits it may only clear */
    uint8_t kind;   /* enum vmcu_reg_kind */
} vmcu_reg_info_t;

/* A named bit field (for READ_SFR "U1STA.OERR"). */
typedef struct {
    const char *reg;
    const char *name;
    uint8_t lsb;
    uint8_t width;
} vmcu_field_info_t;

/* An interrupt source: its vector's ISR (weak, NULL if the firmware has none) and bits. */
typedef struct {
    const char *name; /* "U1RX": the vector is _U1RXInterrupt */
    void (*isr)(void);
    uint8_t order; /* natural order (IRQ number): lower wins between equal priorities */
    uint16_t ifs;
    uint8_t ifs_bit;
    uint16_t iec;
    uint8_t iec_bit;
    uint16_t ipc;
    uint8_t ipc_shift;
} vmcu_irq_info_t;

typedef struct {
    const char *device;
    const vmcu_reg_info_t *regs;
    size_t nregs;
    const vmcu_field_info_t *fields;
    size_t nfields;
    const vmcu_irq_info_t *irqs;
    size_t nirqs;
} vmcu_device_tables_t;

/* What a peripheral model attaches to a register. Any hook may be NULL. */
typedef struct {
    void *ctx;
    /* Bring the storage up to vmcu_now before the firmware (or the link) reads it. */
    void (*refresh)(void *ctx, uint16_t addr);
    /* The firmware changed the register: `val` (masks applied) is already stored. */
    void (*write)(void *ctx, uint16_t addr, uint16_t old, uint16_t val);
    /* The firmware read this FIFO register. */
    void (*pop)(void *ctx, uint16_t addr);
    /* The firmware wrote this transmit register. */
    void (*strobe)(void *ctx, uint16_t addr, uint16_t val);
} vmcu_reg_hooks_t;

/* Attach hooks to the register at addr (one owner per register). */
void vmcu_reg_hook(uint16_t addr, const vmcu_reg_hooks_t *hooks);
/* The SFR file's storage: what the firmware sees, and what the models last saw (one word
 * more, the SFR file's own sentinel). */
extern uint16_t vmcu_sfr_mem[VMCU_SFR_WORDS + 1u];
extern uint16_t vmcu_sfr_shadow[VMCU_SFR_WORDS + 1u];
/* Model side: set a register's value (what the firmware will read). */
static inline void vmcu_reg_set(uint16_t addr, uint16_t val)
{
    unsigned w = (addr >> 1) & (VMCU_SFR_WORDS - 1u);
    vmcu_sfr_mem[w] = val;
    vmcu_sfr_shadow[w] = val;
}
/* Model side: the register's committed value. */
static inline uint16_t vmcu_reg_get(uint16_t addr)
{
    return vmcu_sfr_shadow[(addr >> 1) & (VMCU_SFR_WORDS - 1u)];
}
/* Model side: set/clear bits. */
static inline void vmcu_reg_bits(uint16_t addr, uint16_t mask, int on)
{
    unsigned w = (addr >> 1) & (VMCU_SFR_WORDS - 1u);
    uint16_t v = on ? (uint16_t)(vmcu_sfr_shadow[w] | mask)
                    : (uint16_t)(vmcu_sfr_shadow[w] & ~mask);
    vmcu_sfr_mem[w] = v;
    vmcu_sfr_shadow[w] = v;
}
/* The register named `name` (an SFR of the device), or NULL. */
const vmcu_reg_info_t *vmcu_reg_find(const char *name);
/* Read a register or "REG.FIELD" without side effects, refreshed to now. 0 on success. */
int vmcu_reg_peek(const char *name, uint16_t *value, uint16_t *addr);
/* Commit everything the firmware did (an ISR exit or Idle() boundary). */
void vmcu_sfr_boundary(void);
/* Commit the register store (FIFO read, transmit write) of the last access (a point). */
void vmcu_sfr_commit_pending(void);
/* The firmware is about to load word w of the SFR file, or to store to it (or read and
 * write it in one instruction): points.c calls these from the firmware's points. */
void vmcu_sfr_read(unsigned w);
void vmcu_sfr_write(unsigned w);
/* Idle() was entered: the firmware is not polling. */
void vmcu_sfr_idle_entered(void);
/* The register at addr belongs to the interrupt controller or the CPU priority: a store to
 * it makes the next timing point look for an interrupt to take. */
void vmcu_sfr_irq_word(uint16_t addr);
/* Reset the SFR file to the device's reset values (hooks stay attached). */
void vmcu_sfr_reset(void);

/* ------------------------------------------------------------------ interrupt controller */

/* The vector named `name` ("U1RX" or "_U1RXInterrupt"), or -1. */
int vmcu_irq_find(const char *name);
/* The name of vector id. */
const char *vmcu_irq_name(int id);
/* Set the interrupt flag of vector id (a peripheral event). */
void vmcu_irq_raise(int id);
/* 1 if the flag of vector id is set. */
int vmcu_irq_flag(int id);
/* Call fn(ctx) after the firmware clears the flag of vector id (a model may reschedule). */
void vmcu_irq_on_clear(int id, void (*fn)(void *ctx), void *ctx);
/* Hold off vector id during [t0, t1): not dispatched, as in a long critical section. */
int vmcu_irq_hold(int id, vmcu_time_t t0, vmcu_time_t t1);
/* Stall the main loop during [t0, t1): Idle() does not return (ISRs still run), as when a
 * long main-loop task is only interrupted; it returns at t1. */
int vmcu_main_hold(vmcu_time_t t0, vmcu_time_t t1);

/* ------------------------------------------------------------------ pins */

enum vmcu_edge { VMCU_EDGE_RISE = 1, VMCU_EDGE_FALL = 2, VMCU_EDGE_ANY = 3 };

struct vmcu_pin;
typedef void (*vmcu_pin_listener_t)(void *ctx, struct vmcu_pin *pin, int level);
typedef int (*vmcu_pin_owner_t)(void *ctx, struct vmcu_pin *pin); /* VMCU_OUT_* or -1 */

#define VMCU_PIN_LISTENERS 4

/* One package pin of the device (a port bit). */
typedef struct vmcu_pin {
    const char *name;    /* "RB3" */
    uint16_t tris, port, lat; /* its port's registers */
    uint8_t bit;
    int8_t analog;       /* ANx channel, -1 if none */
    int8_t cn;           /* CNx number, -1 if none */
    uint8_t ext_driven;  /* the board drives it */
    uint8_t ext_level;
    uint8_t level;       /* last input level seen by listeners */
    struct vmcu_encoder *encoder; /* if the board wires it to an encoder channel */
    uint8_t encoder_b;   /* 0: channel A, 1: channel B */
    vmcu_pin_owner_t owner; /* a peripheral that overrides the port as output */
    void *owner_ctx;
    vmcu_pin_listener_t listen[VMCU_PIN_LISTENERS];
    void *listen_ctx[VMCU_PIN_LISTENERS];
    uint8_t nlisten;
    int8_t observed;     /* index in the board's observed outputs, -1 */
    int8_t out_state;    /* last reported VMCU_OUT_* */
} vmcu_pin_t;

/* Output states reported for observed pins. */
enum { VMCU_OUT_LOW = 0, VMCU_OUT_HIGH = 1, VMCU_OUT_Z = 2, VMCU_OUT_DRIVEN = 3 };

/* The pin named "RB3", or NULL. */
vmcu_pin_t *vmcu_pin_find(const char *name);
/* Register pins of a port (at device build). */
vmcu_pin_t *vmcu_pin_add(const char *name, uint16_t tris, uint16_t port, uint16_t lat,
                         uint8_t bit, int8_t analog, int8_t cn);
/* Call fn on every change of the pin's digital input level. */
void vmcu_pin_listen(vmcu_pin_t *pin, vmcu_pin_listener_t fn, void *ctx);
/* The board drives the pin to `level` now (listeners run). */
void vmcu_pin_drive(vmcu_pin_t *pin, int level);
/* The level the board holds the pin at from power-on (not an edge). */
void vmcu_pin_preset(vmcu_pin_t *pin, int level);
/* The pin's digital input level now (0 when analog or unconnected without pull-up). */
int vmcu_pin_input(const vmcu_pin_t *pin);
/* 1 if the pin's ANx input is configured analog (ADPCFG bit clear). */
int vmcu_pin_is_analog(const vmcu_pin_t *pin);
/* Re-evaluate observed outputs and input levels after a port/peripheral change. */
void vmcu_pins_update(void);
/* Attach the ports' register hooks; adpcfg = address of ADPCFG (0 if none), cnpu likewise. */
void vmcu_ports_attach(uint16_t adpcfg, uint16_t cnpu);

/* ------------------------------------------------------------------ encoder */

#define VMCU_ENC_QUEUE 4096u
#define VMCU_ENC_LISTENERS 4

typedef struct {
    vmcu_time_t t0;  /* start */
    vmcu_time_t dur; /* duration */
    uint32_t n;      /* edges (counts, 4x) */
    int8_t dir;      /* +1: A leads B */
} vmcu_enc_seg_t;

/* A quadrature signal generator: segments of (counts, duration), edges evenly spread. */
typedef struct vmcu_encoder {
    vmcu_source_t src;
    vmcu_enc_seg_t q[VMCU_ENC_QUEUE];
    uint32_t head, count;
    vmcu_enc_seg_t cur; /* cur.n == 0: at rest */
    int64_t ph0;        /* phase at the start of cur */
    vmcu_time_t tail;   /* end of the last queued segment */
    void (*listen[VMCU_ENC_LISTENERS])(void *ctx, int before);
    void *listen_ctx[VMCU_ENC_LISTENERS];
    uint8_t nlisten;
} vmcu_encoder_t;

/* Create an encoder and register it as an event source (segment boundaries). */
void vmcu_encoder_init(vmcu_encoder_t *enc, const char *name);
/* Queue counts (signed) over dur cycles from t (or from the end of the previous segment). */
int vmcu_encoder_segment(vmcu_encoder_t *enc, vmcu_time_t t, int32_t counts, vmcu_time_t dur);
/* fn(ctx, 1) just before and fn(ctx, 0) just after the current segment changes. */
void vmcu_encoder_listen(vmcu_encoder_t *enc, void (*fn)(void *ctx, int before), void *ctx);
/* Phase (signed edge count since reset) at time t >= cur.t0. */
int64_t vmcu_encoder_phase(const vmcu_encoder_t *enc, vmcu_time_t t);
/* Edges of the current segment done by time t. */
uint32_t vmcu_encoder_done(const vmcu_encoder_t *enc, vmcu_time_t t);
/* Time of edge k (1-based) of the current segment. */
vmcu_time_t vmcu_encoder_edge_time(const vmcu_encoder_t *enc, uint32_t k);
/* Lower phase of the transition of edge k of the current segment, mod 4. */
unsigned vmcu_encoder_edge_class(const vmcu_encoder_t *enc, uint32_t k);
/* 1 if edge k of the current segment is `edge` on channel b (0 = A, 1 = B). */
int vmcu_encoder_edge_is(const vmcu_encoder_t *enc, uint32_t k, int b, int edge);
/* The first edge after edge `after` of the current segment that is `edge` on channel b,
 * or UINT32_MAX if the segment has none. */
uint32_t vmcu_encoder_next_edge(const vmcu_encoder_t *enc, uint32_t after, int b, int edge);
/* Level of channel b at time t. */
int vmcu_encoder_level(const vmcu_encoder_t *enc, vmcu_time_t t, int b);

/* ------------------------------------------------------------------ outputs */

enum vmcu_out_type {
    VMCU_EV_UART_TX = 1,
    VMCU_EV_PIN,
    VMCU_EV_PWM,
    VMCU_EV_TRAP,
    VMCU_EV_HANG,
    /* A byte moved to a UART's shift register: it is on the wire from t for `count` cycles
     * (a = unit, b = byte, c = UxBRG, d = frame bits). Lets a bench engine deliver the byte
     * to another MCU before it is complete (docs/engine.md); the control link skips it. */
    VMCU_EV_UART_SHIFT,
    /* The harness's I2C master: one per byte read (a = address, b = byte, c = index, d =
     * VMCU_I2CF_LAST on the byte the master NACKs) and one at the STOP (d = VMCU_I2CF_STOP |
     * the NACK flags, c = bytes written that the slave ACKed, count = bytes transferred). */
    VMCU_EV_I2C,
    /* An output-compare PWM waveform changed (a = OC unit, b = VMCU_OUT_* of its pin, c =
     * OCxR, d = PRy, count = period in cycles, 0 when the channel left PWM mode): the pin is
     * a clock, reported once, not an edge per period. */
    VMCU_EV_OC,
    /* The device reset (a = enum vmcu_reset_cause, c = RCON after the reset, name = why);
     * the firmware starts again at the same virtual time. */
    VMCU_EV_RESET,
    /* A torn access (timed mode): an ISR wrote a value wider than 16 bits that the code it
     * interrupted was halfway through reading, or read or wrote one it was halfway through
     * writing (a = enum vmcu_torn_kind, name = both sites and the values, as text). */
    VMCU_EV_TORN
};

enum vmcu_torn_kind {
    VMCU_TORN_READ = 1,  /* the code read a mix of the old and the ISR's value */
    VMCU_TORN_WRITE = 2, /* the ISR read the code's half-written value */
    VMCU_TORN_LOST = 3   /* the ISR wrote it between the halves of the code's write: a mix stays */
};

/* VMCU_EV_I2C flags. */
enum {
    VMCU_I2CF_NACK_ADDR = 1, /* no slave acknowledged the address */
    VMCU_I2CF_NACK_DATA = 2, /* the slave did not acknowledge a written byte */
    VMCU_I2CF_LAST = 4,      /* the last byte read (the master answered NACK) */
    VMCU_I2CF_STOP = 8       /* the STOP condition that ends the transaction */
};

/* One observable output, time-stamped. */
typedef struct {
    uint8_t type;
    uint8_t a;       /* UART: unit; PIN: state; PWM: channel; TRAP: kind; I2C: address */
    uint8_t b;       /* UART: byte; PWM: flags; I2C: byte */
    uint16_t c;      /* PWM: PDC; I2C: index */
    uint16_t d;      /* PWM: PTPER; I2C: flags */
    uint32_t count;  /* HANG: dispatches; I2C: bytes at the STOP */
    vmcu_time_t t;
    const char *name; /* PIN: output name; TRAP/HANG: vector or reason */
} vmcu_event_t;

/* RESET: a reset where no restart point exists (vmcu_run_firmware), the run ends. */
enum { VMCU_TRAP_VECTOR = 1, VMCU_TRAP_MAIN_RETURNED = 2, VMCU_TRAP_NO_IDLE = 3,
       VMCU_TRAP_RESET = 4 };

/* Append an output to the log (the driver drains it). */
void vmcu_out(const vmcu_event_t *ev);
/* Events logged since the last vmcu_out_clear(). */
const vmcu_event_t *vmcu_out_events(size_t *count);
/* Empty the log. */
void vmcu_out_clear(void);

/* ------------------------------------------------------------------ core */

/* What Idle() does when it reaches the horizon (the control link, real-time pacing, or a C
 * test). Returns 1 to go on (a new horizon is set), 0 to make Idle() return at once. */
typedef struct {
    int (*reached)(void);
    /* The process must stop (trap, hang): flush what the driver has. */
    void (*fatal)(void);
    /* The output log is long: pass it on now (NULL: let it grow). */
    void (*drain)(void);
} vmcu_driver_t;

extern const vmcu_driver_t *vmcu_driver;
/* Run events up to and including this time before asking the driver. */
extern vmcu_time_t vmcu_horizon;

/* Exit codes of the sim process. */
enum { VMCU_EXIT_OK = 0, VMCU_EXIT_USAGE = 2, VMCU_EXIT_TRAP = 3, VMCU_EXIT_HANG = 4 };

/* Set the horizon of the next run. */
void vmcu_run_until(vmcu_time_t t);
/* Report a trap/hang and end the process with `code`. */
void vmcu_fatal(int code, const vmcu_event_t *ev);
/* If set, called by vmcu_fatal() before it exits (the C tests longjmp out of it). */
extern void (*vmcu_fatal_hook)(int code, const vmcu_event_t *ev);
/* Counters for benchmarks and docs. */
typedef struct {
    uint64_t isr_calls;
    uint64_t idle_calls;
    uint64_t sfr_accesses;
    uint64_t events;
    uint64_t clrwdt;
    uint64_t resets;
    uint64_t preemptions; /* ISRs taken at a timing point, not in Idle() */
    uint64_t fw_cycles;   /* cycles spent in firmware code (timed mode, slow points) */
    uint64_t mem_points;  /* data-access timing points passed (0: a build without them) */
    uint64_t idle_cycles; /* cycles the CPU slept in Idle() (its load is the rest) */
} vmcu_stats_t;
extern vmcu_stats_t vmcu_stats;

/* ------------------------------------------------------------------ inputs (timed) */

/* Pin level change at t. */
int vmcu_input_pin(vmcu_time_t t, vmcu_pin_t *pin, int level);
/* Periodic pulse on pin: rising at t, t+period, ...; high for width. period 0 stops it. */
int vmcu_input_periodic(vmcu_time_t t, vmcu_pin_t *pin, vmcu_time_t period, vmcu_time_t width);
/* Analog input (microvolts) of channel ch (0..15, or VMCU_AN_VREFP/VMCU_AN_VREFN/VMCU_AN_AVDD). */
int vmcu_input_analog(vmcu_time_t t, int ch, int32_t uv);
/* A plain callback at t (board emulation steps). */
int vmcu_input_call(vmcu_time_t t, void (*fn)(void *ctx), void *ctx);
/* Wake the scheduler at t (e.g. the end of an interrupt hold). */
int vmcu_input_wake(vmcu_time_t t);
/* Reset the input queue. */
void vmcu_inputs_reset(void);

#define VMCU_AN_CHANNELS 16
enum { VMCU_AN_VREFP = 16, VMCU_AN_VREFN = 17, VMCU_AN_AVDD = 18, VMCU_AN_COUNT = 19 };
/* Microvolts on each analog input (read by the ADC model). */
extern int32_t vmcu_analog_uv[VMCU_AN_COUNT];
/* Called before an analog input changes, so the ADC can catch up with the old value. */
extern void (*vmcu_analog_before_change)(void);

/* ------------------------------------------------------------------ UART line */

enum { VMCU_RXF_FRAMING = 1, VMCU_RXF_PARITY = 2, VMCU_RXF_BREAK = 4 };

struct vmcu_uart;
/* Queue bytes on the UART's RX wire from t at `baud` (0: the UART's own rate). */
int vmcu_uart_send(struct vmcu_uart *u, vmcu_time_t t, const uint8_t *bytes,
                   const uint8_t *flags, size_t n, uint32_t baud);
/* One byte another MCU put on the RX wire during [start, done] at its rate `baud`. The start
 * may be in the past (the byte was learnt late) as long as done is not; bytes must come in
 * order. */
int vmcu_uart_wire_byte(struct vmcu_uart *u, vmcu_time_t start, vmcu_time_t done, uint8_t byte,
                        uint8_t flags, uint32_t baud);

/* ------------------------------------------------------------------ device and board */

/* The named things a board wires: inputs the harness drives, outputs it observes. */
typedef struct {
    const char *name; /* "heartbeat" */
    const char *pin;  /* "RE8" */
} vmcu_board_pin_t;

typedef struct {
    const char *name; /* "tx" */
    const char *pin;  /* "RC13" */
    uint8_t driven_z; /* report "driven"/"z" instead of the level */
} vmcu_board_output_t;

typedef struct {
    const char *name;   /* "dspid" */
    uint32_t fcy_hz;
    const vmcu_board_pin_t *inputs;
    size_t ninputs;
    const vmcu_board_output_t *outputs;
    size_t noutputs;
    /* Wire the encoder(s), analog levels and UART lines after the device is built. */
    void (*wire)(void);
} vmcu_board_t;

typedef struct {
    const vmcu_device_tables_t *tables;
    /* Create the peripheral models and attach them to the SFR file. */
    void (*build)(void);
    /* The board has wired its signals (encoders to pins): models may look at them. */
    void (*wired)(void);
    /* The device's UART n (1-based), for the link and the board. */
    struct vmcu_uart *(*uart)(int n);
    /* The effective duty of PWM channel ch (1-based) as last reported; -1 if none. */
    int (*pwm_state)(int ch, uint16_t *pdc, uint16_t *ptper, uint8_t *flags);
    /* The device's I2C module n (1-based) for the harness's bus master; NULL (or no
     * function) if none. */
    struct vmcu_i2c *(*i2c)(int n);
} vmcu_device_t;

/* Provided by the device file (dev_*.c) and the board file (board_*.c) linked in. */
extern const vmcu_device_t vmcu_device;
extern const vmcu_board_t vmcu_board;
/* The board's encoders (set by its wire()). */
extern vmcu_encoder_t *vmcu_board_encoder[2];

/* Build device and board, apply reset values; fcy 0 keeps the board's. */
void vmcu_init(uint32_t fcy);
/* Reset virtual time, models and inputs to power-on (the C tests run many scenarios). */
void vmcu_reset(void);
/* Register a model's reset function: the chip's own state back to its reset values, at
 * power-on (vmcu_reset) and at every device reset (vmcu_device_reset), after the SFR reset. */
void vmcu_on_reset(void (*fn)(void *ctx), void *ctx);
/* Register a power-on function for state that is the world's, not the chip's (levels the
 * board drives, encoder motion, bytes on a wire): vmcu_reset only. */
void vmcu_on_power_on(void (*fn)(void *ctx), void *ctx);

/* ------------------------------------------------------------------ execution time (timing.c) */

/* What firmware code costs in the timed mode, in instruction cycles (docs/vmcu.md "Time"). */
typedef struct {
    uint16_t block;  /* a basic block of firmware code (a SanitizerCoverage trace-pc point) */
    uint16_t mem;    /* a load or store of firmware data outside the stack */
    uint16_t sfr;    /* a register access */
    uint16_t entry;  /* interrupt entry: the latency from the flag to the ISR's first cycle */
    uint16_t retfie; /* RETFIE */
    uint16_t jitter; /* arrival fuzzing: a seeded 0..jitter extra cycles per block (0: off) */
    uint16_t stretch; /* arrival fuzzing: at one data access in 64 (seeded), a pause of
                         0..stretch cycles, as if an unseen higher-priority ISR ran there */
} vmcu_costs_t;

/* 0: firmware code runs in zero time (interrupts only at Idle()); 1: timed. */
extern int vmcu_timed;
/* The timing points count: the timed mode, and the firmware's code is what runs (not while
 * the node is switched out to its engine, whose exit may run instrumented destructors). */
extern int vmcu_points_on;
/* The driver hands control over (1) and gets it back (0). */
void vmcu_timing_switched_out(int out);
extern vmcu_costs_t vmcu_costs;
/* The default cost table. */
extern const vmcu_costs_t vmcu_costs_default;
/* The timing points' fast path runs while vmcu_now + cost < vmcu_deadline. */
extern VMCU_LOCAL vmcu_time_t vmcu_deadline;
/* Which points take the slow path changed (mode, costs, a wide access halfway). */
void vmcu_points_update(void);
/* Select the mode and the costs (NULL: the defaults); seed drives the jitter. -1 (nothing
 * changed) for the timed mode on a zero-time build (vmcu_zero_time_build). */
int vmcu_timing_set(int timed, const vmcu_costs_t *costs, uint64_t seed);
/* Defined (1) only in a zero-time build of a node: its firmware has no timing points. */
extern const int vmcu_zero_time_build __attribute__((weak));
/* A source's next event moved earlier, to t (vmcu_source_at): the points' deadline too. */
void vmcu_timing_event_at(vmcu_time_t t);
/* Something changed that may make an interrupt takeable: look at the next timing point. */
extern int vmcu_sched_dirty;
static inline void vmcu_timing_dirty(void)
{
    vmcu_deadline = 0;
    vmcu_sched_dirty = 1;
}
/* A register was handed out: the next timing point commits what the firmware stores. */
static inline void vmcu_timing_commit_next(void)
{
    vmcu_deadline = 0;
}
/* Firmware spent `cost` cycles (timed mode): fire what is due, take interrupts. */
void vmcu_point_slow(vmcu_time_t t);
static inline void vmcu_point(unsigned cost)
{
    vmcu_time_t t = vmcu_now + cost;
    if (__builtin_expect(!vmcu_points_on, 0))
        return;
    if (__builtin_expect(t < vmcu_deadline, 1))
        vmcu_now = t;
    else
        vmcu_point_slow(t);
}
/* Fire every event at or before t (yielding to the driver at the horizon), then move there. */
void vmcu_advance_to(vmcu_time_t t);
/* The earliest event of any source. */
vmcu_time_t vmcu_next_event(void);
/* DISI: interrupts of priority 1-6 are held until this cycle (exclusive). */
extern vmcu_time_t vmcu_disi_until;
/* 1 while the CPU sleeps in Idle() (a watchdog time-out then wakes it, no reset). */
extern int vmcu_in_idle;
/* Idle() returns at its next look (the watchdog woke the CPU). */
extern int vmcu_wake_request;
/* Reset the timing state (power-on and device reset). */
void vmcu_timing_reset(void);
/* Hook DISICNT (device build). */
void vmcu_timing_attach(void);
/* A basic block of cost c, with the jitter of arrival fuzzing. */
unsigned vmcu_block_cost_of(unsigned c);
/* A data access's cost, with the stretch of arrival fuzzing. */
unsigned vmcu_mem_cost(void);
/* The second half of an access wider than 16 bits: a data access, every one stretched under
 * arrival fuzzing (the window between the halves is what tears). */
unsigned vmcu_window_cost(void);

/* ------------------------------------------------------------------ torn accesses (points.c) */

/* At a timing point's slow path and at every boundary: finish an access wider than 16 bits
 * that is still under way (its second half) and put back a torn value shown to a load. */
void vmcu_wide_settle(void);
/* An ISR's data access at p (its site: a return address in the firmware): while a wide
 * access is halfway, one that touches it is a torn access. */
void vmcu_wide_watch(const void *p, const void *site, int store);
/* 1 while a wide access is halfway: every point looks at its address (vmcu_wide_watch). */
extern int vmcu_wide_halfway;
/* Zero-time mode, a busy-wait: let the next event happen. */
void vmcu_spin_step(void);

/* ------------------------------------------------------------------ resets (reset.c) */

enum vmcu_reset_cause {
    VMCU_RESET_POR = 1,  /* power-on (a power cycle from the harness): RCON = POR | BOR */
    VMCU_RESET_BOR = 2,  /* brown-out: BOR */
    VMCU_RESET_MCLR = 3, /* the MCLR pin: EXTR */
    VMCU_RESET_SWR = 4,  /* the RESET instruction (also XC16's default trap handler): SWR */
    VMCU_RESET_WDT = 5,  /* watchdog time-out: WDTO */
    VMCU_RESET_TRAP = 6  /* trap conflict: TRAPR */
};
/* The configuration words the firmware's config_bits.c sets (generated by
 * tools/gen_config.py); a firmware without one gets the erased words' defaults. */
typedef struct {
    uint8_t wdt_on;     /* FWDTEN */
    uint16_t wdt_psa;   /* FWPSA: 1, 8, 64 or 512 */
    uint16_t wdt_psb;   /* FWPSB: 1..16 */
} vmcu_config_t;
extern const vmcu_config_t vmcu_firmware_config __attribute__((weak));
/* The watchdog period in cycles (2 ms nominal x FWPSA x FWPSB), 0 when it is off. */
vmcu_time_t vmcu_wdt_period(void);
/* Run the firmware's main() from a restart point: a device reset comes back here and calls
 * it again. Returns when main() returns. */
void vmcu_run_firmware(int (*fw_main)(void));
/* Reset the device now, in place: fresh .data/.bss, SFRs at their reset values with RCON's
 * cause bit, models reset, the world (inputs, time, the control link) kept; the firmware
 * starts again from vmcu_run_firmware(). Without a restart point (a C test of the models)
 * it is a fatal trap. */
__attribute__((noreturn)) void vmcu_device_reset(enum vmcu_reset_cause cause, const char *why);
/* 1 inside vmcu_run_firmware (a device reset restarts main()), 0 elsewhere. */
int vmcu_can_reset(void);
/* A reset at virtual time t, from outside (the harness: POR, BOR, MCLR). */
int vmcu_reset_at(vmcu_time_t t, enum vmcu_reset_cause cause);
/* Restart the watchdog (CLRWDT, and at every reset). */
void vmcu_wdt_clear(void);
/* Attach the watchdog (device build). */
void vmcu_wdt_attach(void);
const char *vmcu_reset_cause_name(int cause);

/* A board input or observed output by name, or a raw pin name ("RB3"). */
vmcu_pin_t *vmcu_board_pin(const char *name);

#endif /* VMCU_H */
