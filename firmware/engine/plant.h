/*
 * The motor plant around one motor controller, in C: DC motor + gearbox + wheel, the encoder
 * with its faults, the H-bridge and the current sense, stepped once per 1 ms window.
 *
 * The reference model is hil/plant.py (DcMotorPlant.step_exact) with hil/emulators/
 * plant_feed.py and encoder.py; this file evaluates the same IEEE-754 double expressions in
 * the same order with the same libm calls (exp, log, pow, floor), so its trajectories are
 * bit-exact with Python's (tests/test_engine_plant.py checks every ms of the shared
 * scenarios). Parameter sets: fixtures/plants/NAME.toml, sent by the harness.
 */
#ifndef ENGINE_PLANT_H
#define ENGINE_PLANT_H

#include <stdint.h>

typedef struct {
    double supply_v, resistance_ohm, ke, inertia, friction, coulomb;
    double gear_ratio, wheel_diameter_mm;
    int32_t encoder_cpr, decoding;
    double volts_per_amp, offset_v;
    double load_viscous, generator_ke, generator_resistance_ohm;
    int has_load_resistance; /* 0: open circuit (no generator load) */
    double load_resistance_ohm;
} plant_params_t;

typedef struct {
    double w;              /* motor shaft, rad/s */
    double position_counts;
    double current_a;
    double voltage_v;
    double mean_current_a; /* over the last step */
} plant_state_t;

/* Advance dt_s with this duty (0..1) and H-bridge state; returns the new whole counts. */
int32_t plant_step_exact(const plant_params_t *p, plant_state_t *s, double dt_s, double duty,
                         int enabled);
/* Encoder counts per radian of the motor shaft, and the rim speed. */
double plant_counts_per_rad(const plant_params_t *p);
double plant_rim_speed_mm_s(const plant_params_t *p, const plant_state_t *s);

/* ------------------------------------------------------------------ the feed */

#define PLANT_FAULTS 64
#define PLANT_HISTORY 20000 /* windows of counts_out kept (20 s) */

/* LOSE_A: channel A carries no edge; ENCODER_REVERSED: channels A and B swapped (the
 * firmware counts the other way); MOTOR_REVERSED: the motor's leads swapped (a forward duty
 * turns it backwards). The last three hold from `window` for `windows` (0: for ever). */
enum {
    PLANT_FAULT_LOAD = 1,
    PLANT_FAULT_GLITCH,
    PLANT_FAULT_LOSE_A,
    PLANT_FAULT_ENCODER_REVERSED,
    PLANT_FAULT_MOTOR_REVERSED
};

typedef struct {
    uint8_t kind;
    int64_t window; /* first window */
    int64_t windows; /* LOSE_A: how many (0: for ever) */
    double value;   /* LOAD: ohms (NaN: open); GLITCH: counts */
} plant_fault_t;

typedef struct plant {
    unsigned node;       /* the motor controller it is wired to */
    int pwm_channel;     /* 1-based */
    int encoder_channel; /* 0-based */
    int adc_channel;     /* AN1 */
    void *hbridge_pin;   /* the node's H-bridge enable output */
    plant_params_t p;
    plant_state_t s;
    int64_t counts_in, counts_out;
    plant_fault_t faults[PLANT_FAULTS];
    unsigned nfaults;
    int32_t last_code; /* ADC code of the last volts sent (only changes are sent) */
    /* The inputs and results of the last step, for the harness's trace and the check against
     * the Python model. */
    double duty;
    int hbridge;
    int32_t counts;  /* whole counts of the segment sent */
    double volts;
    int64_t history[PLANT_HISTORY]; /* counts_out at the end of window k, k mod size */
    int64_t window;  /* the next window to step */
    uint64_t stepped_at; /* ns: start of the window last stepped */
} plant_t;

/* One window: apply the faults due, step the motor, fill counts and volts. Returns the
 * encoder segment's counts (0 when the encoder sends no edges). */
int32_t plant_window(plant_t *pl, int64_t window, double duty, int hbridge);
/* Add a fault; -1 when the table is full. */
int plant_add_fault(plant_t *pl, const plant_fault_t *f);
/* counts_out as it was at the end of `window` (recent windows only); 0 on success. */
int plant_counts_out_after(const plant_t *pl, int64_t window, int64_t *out);

#endif /* ENGINE_PLANT_H */
