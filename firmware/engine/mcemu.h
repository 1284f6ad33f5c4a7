/*
 * A motor-controller emulator (docs/engine.md, "Motor-controller emulators"): a slave on a
 * node-mastered motor-controller bus that behaves like a dsPID board as the supervisor sees
 * it, without running dsPID. It exists so that a supervisor firmware (dsODO) can be tested
 * against controllers whose behaviour the test controls (a reply late, lost, corrupted, a
 * wheel that is not what its encoder says), and so that such a bench runs one firmware
 * instead of three.
 *
 * What it models, per the catalogue (protocol/catalog.toml [nodes.mc]):
 *   - the receive path: the firmware's own layer-3 state machine (common/proto_rx.c) on the
 *     down wire, its 1 ms receive timeout, addressing by ID or broadcast '0', the length
 *     check of the command table, every error latched in a status that `e` reads and clears;
 *   - the ID: PROTO_STARTUP_ID ('9') at power-on, `I` honoured only while the chip select is
 *     high and only for an ID of PROTO_ASSIGNABLE_IDS; commands run only after the first chip
 *     select (dsPID waits for CN5 before it enables its command table);
 *   - replies `@ id cmd len data chk` to P V C A G R e (its own ID, the request's command, also
 *     for broadcast requests), queued until the TX enable is high, then sent back to back at
 *     the bus's rate; the TX pin drives the return wire exactly while the TX enable is high
 *     (after the enable), so two emulators enabled at once are contention as on the board;
 *   - the wheel, on the engine's 1 ms grid: at each window start the counts of the window
 *     just ended are sampled into the accumulator (`A`/`P` return and reset it), the speed
 *     reference ramps one step towards the `W` setpoint (dsPID's rates: 1000 mm/s^2 up,
 *     2500 mm/s^2 down, a reversal brakes to 0 first), and the wheel turns at that reference
 *     for the window (perfect tracking: no motor, no PID lag); `H` zeroes setpoint and
 *     reference at once, so the wheel stands from the next window start;
 *   - the heartbeat watchdog: no rising edge for hb_lost_ms (5) stops the wheel, latches -40
 *     and counts the event; the next rising edge recovers (the setpoint stays 0);
 *   - `S` as `W` (the model has no overload to keep latched);
 *   - `G`'s state bits as dsPID sets them: a status latched, the heartbeat lost now, stopped
 *     by the watchdog since the last `W`, `S` or `H` (no overload: the model has no current limit).
 *
 * What the test controls (mcemu_ctl): a delay added to every reply, the next N requests
 * that have a reply dropped (not acted on, nothing sent: the supervisor sees a timeout and
 * `A`'s counts stay for the next poll), the checksum of the next N replies corrupted (sent,
 * counts taken: lost as on a noisy wire), a wheel-speed scale error (the wheel really moves
 * `scale` times what its encoder reports: counts, speed and the supervisor's odometry
 * unchanged, the truth scaled), and muting (no reply at all, TX three-state; commands still
 * run, as with a broken TX line).
 *
 * The model is independent of the engine: it gets timed inputs (pin edges, down-wire bytes)
 * and is advanced to a time; what it sends and when its TX pin drives go out through the
 * callbacks. The engine advances it after the nodes of a quantum have run, so every input up
 * to the quantum's end is known when it decides, and a byte it starts in (B, E] ends after E,
 * in the master's future (docs/engine.md, "Synchronisation").
 */
#ifndef ENGINE_MCEMU_H
#define ENGINE_MCEMU_H

#include <stdint.h>

#include "bus.h"
#include "proto.h"

#define MCEMU_QUEUE 256    /* timed inputs not yet processed */
#define MCEMU_TX 512       /* reply bytes waiting for the TX enable */
#define MCEMU_NAME_MAX 32
#define MCEMU_WINDOW_NS 1000000u

/* The inputs a net can drive (their names on the link and in bench files). */
enum { MCEMU_IN_CS = 0, MCEMU_IN_TXEN = 1, MCEMU_IN_HEARTBEAT = 2, MCEMU_INPUTS = 3 };

/* Test hooks (EQ_MCEMU_CTL op). */
enum {
    MCEMU_CTL_DELAY = 1,   /* ns added to every reply from now on (0: none) */
    MCEMU_CTL_DROP = 2,    /* the next N replies are not sent */
    MCEMU_CTL_CORRUPT = 3, /* the next N replies go out with a wrong checksum */
    MCEMU_CTL_SCALE = 4,   /* true wheel travel = scale x what the encoder reports */
    MCEMU_CTL_MUTE = 5     /* 1: no replies, TX three-state; 0: answer again */
};

typedef struct {
    uint8_t start_id;          /* the ID at power-on (PROTO_STARTUP_ID) */
    uint8_t wait_for_cs;       /* 1: commands run only after the first chip select (dsPID) */
    uint32_t baud;             /* of the replies (the bus's) */
    uint64_t latency_ns;       /* a request's last byte to its reply being ready */
    double accel_mm_s2;        /* ramp rate while |reference| rises */
    double decel_mm_s2;        /* ... while it falls */
    double mm_per_count;       /* encoder resolution: nominal wheel travel per count */
    double wheel_diameter_mm;  /* nominal: the kinematics scales by actual / nominal */
    double current_offset_ma;  /* reported current = offset + per_mm_s x |speed| */
    double current_ma_per_mm_s;
    uint32_t hb_lost_ms;       /* heartbeat watchdog (0: none) */
} mcemu_params_t;

typedef struct {
    uint64_t t;
    uint64_t seq;              /* arrival order, for equal times */
    uint8_t kind;              /* 0 pin, 1 byte */
    uint8_t a, b;              /* pin: input, level; byte: the byte, flags */
} mcemu_input_t;

struct mcemu;

/* Where the emulator's outputs go (the engine's bus, or a test's capture). */
typedef struct {
    void (*byte)(void *ctx, struct mcemu *m, const bus_byte_t *b); /* started on the wire */
    void (*drive)(void *ctx, struct mcemu *m, uint64_t t, int driven); /* TX pin */
    void (*note)(void *ctx, struct mcemu *m, uint64_t t, const char *text);
    void *ctx;
} mcemu_out_t;

typedef struct mcemu {
    char name[MCEMU_NAME_MAX];
    mcemu_params_t p;
    mcemu_out_t out;
    unsigned index;            /* among the engine's emulators */
    unsigned bus, slave;       /* where it sits (the engine's) */

    /* Inputs and time. */
    mcemu_input_t queue[MCEMU_QUEUE];
    unsigned nqueue;
    uint64_t seq;
    uint64_t horizon;          /* everything at or before it is decided */
    uint64_t dropped_inputs;   /* the queue was full */
    uint8_t level[MCEMU_INPUTS];

    /* The protocol. */
    proto_rx_t rx;
    uint8_t rx_data[PROTO_MAX_DATA]; /* what rx keeps: every request */
    uint8_t id;
    uint8_t enabled;
    int16_t status;            /* latched, read and cleared by `e` */
    int16_t kp, ki, kd;        /* `K`, kept (they tune nothing here) */
    int32_t kvel;              /* `L`, kept */

    /* The TX side: reply bytes, each with the time it may go. */
    struct {
        uint64_t ready;
        uint8_t byte;
    } tx[MCEMU_TX];
    unsigned tx_head, tx_count;
    uint64_t tx_overflow;
    uint8_t driven;            /* the TX pin drives the return wire */
    uint64_t driven_since;
    uint64_t line_free;        /* the last byte sent is complete */
    uint64_t burst_t0;         /* start of the current back-to-back run of bytes */
    uint32_t burst_k;

    /* The wheel. */
    uint64_t next_window;      /* ns: the next window start to process */
    uint64_t window_t;         /* start of the window now running */
    double target_mm_s;        /* `W` */
    double speed_mm_s;         /* the ramp's reference */
    double window_speed_mm_s;  /* the wheel's speed in the window now running */
    double sampled_mm_s;       /* the speed of the window last sampled (`V`, `A`) */
    double window_travel_mm;   /* the true travel of the window now running */
    double travel_mm;          /* cumulative true travel */
    double count_pos;          /* cumulative nominal counts, continuous */
    int64_t counts_total;      /* floor(count_pos) as sampled */
    int32_t counts;            /* the accumulator since the last `A` / `P` */
    uint64_t last_hb;          /* the last heartbeat rising edge */
    uint8_t hb_lost;
    uint8_t stopped;           /* the watchdog stopped the wheel since the last `W`/`S`/`H` */
    uint16_t hb_missed;

    /* Test hooks. */
    uint64_t delay_ns;
    uint32_t drop_next, corrupt_next;
    double speed_scale;
    uint8_t mute;

    /* Counters. */
    uint32_t requests;         /* packets for it that ran a command */
    uint32_t replies, replies_dropped, replies_corrupted;
} mcemu_t;

/* dsPID's parameters (docs/dspid.md), the rate given: a 58 mm Rino wheel, 0.005061455 mm
 * per count, the ramp of firmware/dspid/ramp.h, a 20 us reply latency, current 0 at rest
 * and 1 mA per mm/s. */
void mcemu_default_params(mcemu_params_t *p, uint32_t baud);
/* Power-on (the parameters copied; the outputs as given). */
void mcemu_init(mcemu_t *m, const char *name, const mcemu_params_t *p, const mcemu_out_t *out);
/* An input pin changes level at t (a net from the master). */
void mcemu_pin(mcemu_t *m, unsigned input, uint64_t t, int level);
/* A byte of the down wire, on the wire over [start, done] (flags: BUS_BYTE_*). */
void mcemu_byte(mcemu_t *m, uint64_t start, uint64_t done, uint8_t byte, uint8_t flags);
/* Process every input, window start and reply byte at or before `to`. */
void mcemu_advance(mcemu_t *m, uint64_t to);
/* A test hook (MCEMU_CTL_*) from time `now` (the engine's); -1 if op or value is bad. */
int mcemu_ctl(mcemu_t *m, uint64_t now, unsigned op, int64_t value, double real);
/* The true wheel travel (mm) of the window starting at `window_start` (the emulator must
 * have been advanced to it), before the kinematics' actual / nominal scaling. */
double mcemu_window_travel_mm(const mcemu_t *m, uint64_t window_start);

#endif /* ENGINE_MCEMU_H */
