/*
 * A firmware image on the virtual dsPIC30F built as a *node*: a shared object the bench
 * engine (firmware/engine/, docs/engine.md) loads once per MCU of a bench. Everything in the
 * object is local (a linker version script exports only `vmcu_node`), so each loaded copy has
 * its own firmware and vmcu state. The engine runs the firmware on a coroutine of its own: the
 * node's Idle() gives control back through env->yield when it reaches the horizon the engine
 * set, and a trap or hang ends the node through env->died, never the process.
 *
 * Times cross this interface in nanoseconds of virtual time; the node converts them to its
 * instruction cycles as the control link does (an input at ns takes effect at cycle
 * ceil(ns Fcy / 1e9), a run covers every cycle up to floor(until Fcy / 1e9)).
 */
#ifndef VMCU_NODE_API_H
#define VMCU_NODE_API_H

#include <stddef.h>
#include <stdint.h>

#define VMCU_NODE_ABI 2

/* What the engine gives a node. */
typedef struct vmcu_node_env {
    /* The node reached its horizon: switch back to the engine (returns when resumed). */
    void (*yield)(void *ctx);
    /* The node trapped or hung (code: VMCU_EXIT_TRAP / VMCU_EXIT_HANG): switch back to the
     * engine for good; never returns. */
    void (*died)(void *ctx, int code);
    void *ctx;
    uint32_t fcy_hz; /* 0: the board's */
} vmcu_node_env_t;

/* One output of a node, as the engine reads it (a copy of the vmcu's event log entry). */
typedef struct vmcu_node_event {
    uint8_t type;    /* VMCU_EV_* (vmcu.h) */
    uint8_t a, b;
    uint16_t c, d;
    uint32_t count;
    uint64_t t_ns;   /* floor(cycles 1e9 / Fcy) */
    uint64_t t_cyc;
    const char *name;
} vmcu_node_event_t;

/* The node's functions. Pins and UARTs are handles obtained by name once. */
typedef struct vmcu_node_api {
    uint32_t abi; /* VMCU_NODE_ABI */
    /* Build the device and board (power-on reset). 0 on success. */
    int (*init)(const vmcu_node_env_t *env);
    /* The coroutine's entry: the firmware's main(); never returns (a return is a trap). */
    void (*start)(void);
    const char *(*device)(void);
    const char *(*board)(void);
    uint32_t (*fcy)(void);

    /* Run every event at or before until_ns on the next resume. */
    void (*run_until)(uint64_t until_ns);
    /* The node's virtual time (ns, floor). */
    uint64_t (*now_ns)(void);

    /* A board pin ("heartbeat", "tx", "RB2"), NULL if none. */
    void *(*pin)(const char *name);
    /* Its level from power-on (before start; not an edge). */
    void (*pin_preset)(void *pin, int level);
    /* Drive an input pin from t_ns. 0, or -1 if t_ns is in the node's past. */
    int (*pin_input)(void *pin, uint64_t t_ns, int level);
    /* A board output's VMCU_OUT_* state now (what the engine routes). */
    int (*pin_state)(void *pin);
    /* Encoder channel (0-based) motion: counts over dur_ns from t_ns. */
    int (*encoder)(int channel, uint64_t t_ns, int32_t counts, uint64_t dur_ns);
    /* Analog input ch (0..15, or VMCU_AN_VREFP/N, AVDD) in microvolts from t_ns. */
    int (*analog)(int channel, uint64_t t_ns, int32_t uv);
    /* A UART of the device (1-based), NULL if none. */
    void *(*uart)(int unit);
    /* Bytes on that UART's RX wire, back to back from t_ns at baud (0: the UART's own
     * rate), with per-byte VMCU_RXF_* flags (NULL: none). */
    int (*uart_rx)(void *uart, uint64_t t_ns, const uint8_t *bytes, const uint8_t *flags,
                   size_t n, uint32_t baud);
    /* One byte another MCU sent: on the wire over [start_ns, done_ns] at its rate `baud`;
     * start_ns may be in the node's past (the engine learnt the byte at its start), done_ns
     * may not. */
    int (*uart_byte)(void *uart, uint64_t start_ns, uint64_t done_ns, uint8_t byte,
                     uint8_t flags, uint32_t baud);
    /* The effective duty of PWM channel ch (1-based): 0, or -1 if none. */
    int (*pwm)(int channel, uint16_t *pdc, uint16_t *ptper, uint8_t *flags);

    /* A control-link request (docs/vmcu.md: SET_PIN ... READ_SFR, not RUN_UNTIL or QUIT);
     * answers (VAR, SFR, ERROR frames) are appended to the node's output buffer. */
    void (*request)(uint8_t type, const uint8_t *payload, size_t len);
    /* The answer frames so far, and emptying them. */
    const uint8_t *(*answers)(size_t *len);
    void (*answers_clear)(void);

    /* The event log since the last clear. */
    size_t (*events)(vmcu_node_event_t *out, size_t cap, size_t from);
    size_t (*event_count)(void);
    void (*events_clear)(void);

    /* Counters (vmcu_stats). */
    void (*stats)(uint64_t *events, uint64_t *isr_calls, uint64_t *idle_calls,
                  uint64_t *sfr_accesses);
} vmcu_node_api_t;

#endif /* VMCU_NODE_API_H */
