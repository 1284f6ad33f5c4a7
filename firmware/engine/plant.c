#include "plant.h"

#include <math.h>

/* Python's max(0.0, x) and min(1.0, x): the first argument unless the second is beyond it. */
static double clamp_duty(double duty)
{
    double d = 0.0 < duty ? duty : 0.0;
    return d < 1.0 ? d : 1.0;
}

double plant_counts_per_rad(const plant_params_t *p)
{
    return (double)(p->encoder_cpr * p->decoding) / (2 * M_PI);
}

double plant_rim_speed_mm_s(const plant_params_t *p, const plant_state_t *s)
{
    return s->w / p->gear_ratio * p->wheel_diameter_mm / 2.0;
}

/* dw/dt = a - k w - c sign(w), per unit inertia (DcMotorPlant._linear). */
static void linear(const plant_params_t *p, double duty, int enabled, double *a, double *k,
                   double *c)
{
    double cl = p->load_viscous;
    if (p->generator_ke != 0.0 && p->has_load_resistance)
        cl += pow(p->generator_ke, 2.0) / (p->generator_resistance_ohm + p->load_resistance_ohm);
    double aa, kk;
    if (enabled) {
        double v = (2.0 * duty - 1.0) * p->supply_v;
        aa = p->ke * v / p->resistance_ohm;
        kk = pow(p->ke, 2.0) / p->resistance_ohm + p->friction + cl;
    } else {
        aa = 0.0;
        kk = p->friction + cl;
    }
    *a = aa / p->inertia;
    *k = kk / p->inertia;
    *c = p->coulomb / p->inertia;
}

int32_t plant_step_exact(const plant_params_t *p, plant_state_t *s, double dt_s, double duty,
                         int enabled)
{
    duty = clamp_duty(duty);
    double a, k, c;
    linear(p, duty, enabled, &a, &k, &c);
    double before = floor(s->position_counts);
    double w = s->w, t_left = dt_s, travel = 0.0;
    while (t_left > 0.0) {
        double sign;
        if (w == 0.0) {
            if (fabs(a) <= c)
                break; /* stiction holds the shaft for the rest of the step */
            sign = a > 0.0 ? 1.0 : -1.0;
        } else {
            sign = w > 0.0 ? 1.0 : -1.0;
        }
        double w_inf = (a - c * sign) / k;
        double decay = exp(-k * t_left);
        double w_end = w_inf + (w - w_inf) * decay;
        if (w != 0.0 && w_end * sign < 0.0) {
            /* Friction brings the shaft to rest inside the step: find when, stop there. */
            double t0 = log((w - w_inf) / -w_inf) / k;
            travel += w_inf * t0 + (w - w_inf) * (1.0 - exp(-k * t0)) / k;
            w = 0.0;
            t_left = t_left - t0;
            continue;
        }
        travel += w_inf * t_left + (w - w_inf) * (1.0 - decay) / k;
        w = w_end;
        t_left = 0.0;
    }
    s->w = w;
    s->position_counts += travel * plant_counts_per_rad(p);
    double v;
    if (enabled) {
        v = (2.0 * duty - 1.0) * p->supply_v;
        s->current_a = (v - p->ke * w) / p->resistance_ohm;
        s->mean_current_a = (v - p->ke * travel / dt_s) / p->resistance_ohm;
    } else {
        v = p->ke * w;
        s->current_a = s->mean_current_a = 0.0;
    }
    s->voltage_v = v;
    return (int32_t)(floor(s->position_counts) - before);
}

int plant_add_fault(plant_t *pl, const plant_fault_t *f)
{
    if (pl->nfaults == PLANT_FAULTS)
        return -1;
    pl->faults[pl->nfaults++] = *f;
    return 0;
}

/* A fault that lasts (windows 0: for ever) acts in this window. */
static int lasting_now(const plant_fault_t *f, int64_t window)
{
    return f->window <= window && (f->windows == 0 || window < f->window + f->windows);
}

/* Take the faults that fire once in this window (load steps, glitches); the bits of the
 * lasting ones active in it (1 << kind: channel A lost, channels swapped, motor reversed). */
static unsigned apply_faults(plant_t *pl, int64_t window, int32_t *glitch)
{
    unsigned active = 0;
    unsigned k = 0;
    for (unsigned i = 0; i < pl->nfaults; i++) {
        plant_fault_t *f = &pl->faults[i];
        int keep = 1;
        int lasting = f->kind == PLANT_FAULT_LOSE_A || f->kind == PLANT_FAULT_ENCODER_REVERSED ||
                      f->kind == PLANT_FAULT_MOTOR_REVERSED;
        if (lasting && lasting_now(f, window)) {
            active |= 1u << f->kind;
        } else if (lasting && f->windows != 0 && window >= f->window + f->windows) {
            keep = 0;
        } else if (f->kind == PLANT_FAULT_LOAD && f->window == window) {
            pl->p.has_load_resistance = !isnan(f->value);
            pl->p.load_resistance_ohm = isnan(f->value) ? 0.0 : f->value;
            keep = 0;
        } else if (f->kind == PLANT_FAULT_GLITCH && f->window == window) {
            *glitch += (int32_t)f->value;
            keep = 0;
        }
        if (keep)
            pl->faults[k++] = *f;
    }
    pl->nfaults = k;
    return active;
}

int32_t plant_window(plant_t *pl, int64_t window, double duty, int hbridge)
{
    int32_t glitch = 0;
    unsigned active = pl->nfaults ? apply_faults(pl, window, &glitch) : 0;
    pl->duty = duty;
    pl->hbridge = hbridge;
    /* Swapped motor leads: the bridge's voltage (2 duty - 1) x supply reaches the motor
     * negated, as the opposite duty would put it. */
    double drive = (active & (1u << PLANT_FAULT_MOTOR_REVERSED)) ? 1.0 - duty : duty;
    int32_t counts = plant_step_exact(&pl->p, &pl->s, 0.001, drive, hbridge);
    pl->counts_in += counts;
    counts += glitch;
    if (active & (1u << PLANT_FAULT_ENCODER_REVERSED))
        counts = -counts; /* A and B swapped: every edge pair in the other order */
    if (active & (1u << PLANT_FAULT_LOSE_A)) {
        counts = 0; /* IC2 (on A) sees no edge, the QEI nets zero from B alone */
    } else {
        pl->counts_out += counts;
    }
    pl->counts = counts;
    pl->volts = pl->p.offset_v + fabs(pl->s.mean_current_a) * pl->p.volts_per_amp;
    pl->history[window % PLANT_HISTORY] = pl->counts_out;
    pl->window = window + 1;
    return counts;
}

int plant_counts_out_after(const plant_t *pl, int64_t window, int64_t *out)
{
    if (window < 0 || window >= pl->window || pl->window - window > PLANT_HISTORY)
        return -1;
    *out = pl->history[window % PLANT_HISTORY];
    return 0;
}
