/*
 * The engine's control link (docs/engine.md, "The control link"): framed requests on stdin,
 * framed outputs on stdout. A frame is type u8, payload length u32 (little-endian), payload.
 * The harness first describes the bench (nodes, buses, plants, heartbeat, host, nets), sends
 * START, then alternates inputs and RUN; the outputs of a run come back before its SYNC.
 */
#ifndef ENGINE_ELINK_H
#define ENGINE_ELINK_H

#include "engine.h"

#define ENGINE_LINK_VERSION 2

/* harness -> engine */
enum {
    EQ_NODE = 0x20,      /* fcy u32, name \0 path */
    EQ_PRESET = 0x21,    /* node u8, level u8, pin */
    EQ_BUS = 0x22,       /* baud u32, master u8 (0xFF host), master unit u8, n u8,
                            n x (node u8, unit u8, len u8, TX pin name) */
    EQ_HEARTBEAT = 0x23, /* period u64, width u64, jitter u64, seed u64, n u8,
                            n x (node u8, len u8, pin name) */
    EQ_PLANT = 0x24,     /* node u8, pwm ch u8, encoder ch u8, adc ch u8, cpr i32, decoding i32,
                            15 x f64 (plant_params_t order, load NaN: open), H-bridge pin */
    EQ_QUANTUM = 0x25,   /* q u64 (0: the largest the bench allows) */
    EQ_HOST = 0x26,      /* bus u8, reply timeout ms u32, turnaround u64, guard u64,
                            poll period ms u32, n u8, n x (len u8 cs pin, len u8 txen pin) */
    EQ_NET = 0x27,       /* node u8, len u8 output name, n u8, n x (node u8, len u8 pin) */
    EQ_OBSERVE = 0x28,   /* plants u8 */
    EQ_ROBOT = 0x29,     /* left node u8, right node u8, wheel diameter left f64, right f64,
                            wheelbase f64 (mm, actual), slip sigma f64, floor sigma f64
                            (mm / sqrt mm), seed u64, record period ms u32 (0: none), x0 f64,
                            y0 f64 (mm), theta0 f64 (rad), sensor node u8 (0xFF: none),
                            range f64, offset f64 (mm), half angle f64 (rad), len u8 pin;
                            a wheel 0x80 | i: motor-controller emulator i */
    EQ_MCEMU = 0x2A,     /* bus u8, start id u8, wait for cs u8, heartbeat lost ms u32,
                            latency ns u64, accel f64, decel f64 (mm/s^2), mm per count f64,
                            wheel diameter f64 (mm, nominal), current offset f64 (mA),
                            current per speed f64 (mA per mm/s), name (the rest); the next
                            slave of that (node-mastered) bus; its inputs are NET sinks
                            0x80 | index, pins "cs", "txen", "heartbeat" */
    EQ_START = 0x2F,
    EQ_NODE_REQ = 0x30,  /* node u8, then a control-link v1 request (type u8, payload) */
    EQ_RUN = 0x31,       /* until u64, check u64, n u8, n x condition */
    EQ_SUBMIT = 0x32,    /* seq u32, mc u8, reply u8, front u8, id u8, cmd u8, timeout ms u32,
                            bytes */
    EQ_HOST_PIN = 0x33,  /* t u64, line u8, which u8 (0 cs, 1 txen), level u8 */
    EQ_POLL = 0x34,      /* on u8, period ms u32, n u8, n x id u8 (0: not polled) */
    EQ_HB = 0x35,        /* op u8 (0 gap first/count, 1 stop, 2 resume), first i64, count i64 */
    EQ_PLANT_FAULT = 0x36, /* node u8, kind u8, window i64, windows i64, value f64 */
    EQ_PLANT_QUERY = 0x37, /* node u8, window i64 -> PLANT_INFO */
    EQ_STATS = 0x38,
    EQ_REALTIME = 0x39,  /* pty u8: answer SYNC, then leave the link for real-time mode
                            (JSON lines on stdout, realtime.c) */
    EQ_OBSTACLE = 0x3A,  /* op u8 (0 add, 1 clear all), x f64, y f64, r f64 (mm); also before
                            START; takes effect at the next window */
    EQ_POSE = 0x3B,      /* -> POSE_INFO (also before START: the start pose) */
    EQ_MCEMU_CTL = 0x3C, /* emu u8, op u8 (MCEMU_CTL_*), value i64, real f64; also before
                            START */
    EQ_MCEMU_QUERY = 0x3D, /* emu u8 -> MCEMU_INFO (also before START) */
    EQ_LINE_FAULT = 0x3E, /* line u8, drop ppm u32, seed u64: a receiver that loses bytes */
    EQ_QUIT = 0x3F
};

enum {
    EERR_NAME = 1,
    EERR_PAST = 2,
    EERR_MALFORMED = 3,
    EERR_FULL = 4,
    EERR_STATE = 5,
    EERR_LOAD = 6
};

/* Serve the harness until QUIT or the end of stdin; the exit status. */
int elink_serve(engine_t *e);

#endif /* ENGINE_ELINK_H */
