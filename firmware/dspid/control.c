#include "control.h"

#include "adc.h"
#include "commands.h"
#include "heartbeat.h"
#include "pwm.h"
#include "timebase.h"
#include "uart1.h"

/* The 'W' range of the catalogue: the ramp's input never exceeds it. */
#define SPEED_SETPOINT_LIMIT_MM_S 999

control_t control;

static uint8_t running(void)
{
    return (uint8_t)(control.enabled && !control.heartbeat_lost && !control.current.overload);
}

static void motor_stop(void)
{
    pwm_neutral();
    hbridge_set(0);
    ramp_halt(&control.ramp);
    pid_reset(&control.pid);
    control.speed_ref_mm_s = 0;
    control.ramp_ref_mm_s = 0;
}

void control_init(void)
{
    control.enabled = 0;
    control.heartbeat_lost = 0;
    control.heartbeat_missed = 0;
    control.stopped = 0;
    ramp_init(&control.ramp);
    pid_init(&control.pid, PID_ROUND_CONVERGENT);
    current_init(&control.current);
    control_set_gains(CONTROL_KP_DEFAULT, CONTROL_KI_DEFAULT, CONTROL_KD_DEFAULT);
    control.speed_ref_mm_s = 0;
    control.ramp_ref_mm_s = 0;
}

void control_enable(void)
{
    motor_stop();
    (void)heartbeat_take_counts();   /* odometry starts at the enable */
    control.enabled = 1;
    hbridge_set(1);                  /* 50 % in locked anti-phase: held still, braking */
    commands_enable();
    uart1_tx_allow();
}

/* Ramp, PID and PWM: once per heartbeat. */
static void control_step(void)
{
    q15_t u;
    int32_t error;
    if (!running()) {
        return;
    }
    control.ramp_ref_mm_s = speed_q15_to_mm_s(ramp_tick(&control.ramp));
    error = (int32_t)control.ramp.ref - speed_mm_s_to_q15(heartbeat_speed);
    control.pid.reference = q15_sat(error * (1L << CONTROL_ERROR_SHIFT));
    control.pid.measured = 0;
    u = pid_step(&control.pid);
    pwm_drive(u);
}

/* Once per TMR1 millisecond: the two safety checks. */
static void control_guard(void)
{
    uint8_t lost = (uint8_t)(heartbeat_ms >= PROTO_HEARTBEAT_LOST_MS);

    if (!control.enabled) {
        return;
    }
    if (lost && !control.heartbeat_lost) {
        control.heartbeat_lost = 1;
        control.heartbeat_missed++;
        motor_stop();
        control.stopped = 1;
        proto_status_set(&mc_status, ST_HEARTBEAT_LOST);
    } else if (!lost && control.heartbeat_lost) {
        control.heartbeat_lost = 0;
        if (!control.current.overload) {
            hbridge_set(1);
        }
    }
    if (current_tick_1ms(&control.current)) {
        motor_stop();
        control.stopped = 1;
        proto_status_set(&mc_status, ST_CURRENT_OVERLOAD);
    }
}

void control_service(void)
{
    if (adc_due) {
        adc_due = 0;
        current_from_adc_sum(&control.current, adc_sum);
    }
    if (timebase_due) {
        timebase_due = 0;
        control_guard();
    }
    if (heartbeat_due) {
        heartbeat_due = 0;
        control_step();
    }
}

void control_set_speed(int16_t mm_s)
{
    if (mm_s > SPEED_SETPOINT_LIMIT_MM_S) {
        mm_s = SPEED_SETPOINT_LIMIT_MM_S;
    } else if (mm_s < -SPEED_SETPOINT_LIMIT_MM_S) {
        mm_s = -SPEED_SETPOINT_LIMIT_MM_S;
    }
    if (control.current.overload) {
        current_rearm(&control.current);
        if (control.enabled && !control.heartbeat_lost) {
            hbridge_set(1);
        }
    }
    control.speed_ref_mm_s = mm_s;
    control.stopped = 0;
    ramp_set_target(&control.ramp, speed_mm_s_to_q15(mm_s));
}

void control_set_speed_no_rearm(int16_t mm_s)
{
    if (control.current.overload) {
        return;                  /* tripped: only a deliberate 'W' restarts it */
    }
    control_set_speed(mm_s);
}

void control_halt(void)
{
    ramp_halt(&control.ramp);
    pid_reset(&control.pid);
    pwm_neutral();
    control.speed_ref_mm_s = 0;
    control.ramp_ref_mm_s = 0;
    control.stopped = 0;          /* 0 is now what the supervisor asked for */
}

uint8_t control_state(void)
{
    uint8_t s = 0;
    if (mc_status.code != ST_OK) {
        s |= PROTO_MC_STATE_ERROR;
    }
    if (control.heartbeat_lost) {
        s |= PROTO_MC_STATE_HB_LOST;
    }
    if (control.current.overload) {
        s |= PROTO_MC_STATE_OVERLOAD;
    }
    if (control.stopped) {
        s |= PROTO_MC_STATE_STOPPED;
    }
    return s;
}

void control_set_gains(int16_t kp_k10000, int16_t ki_k10000, int16_t kd_k10000)
{
    control.kp = pid_gain_from_k10000(kp_k10000);
    control.ki = pid_gain_from_k10000(ki_k10000);
    control.kd = pid_gain_from_k10000(kd_k10000);
    /* the history and output stay: new gains act bumplessly from the current output */
    pid_set_gains(&control.pid, control.kp, control.ki, control.kd);
}
