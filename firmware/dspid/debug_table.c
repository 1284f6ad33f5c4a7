/* The named debug interface of dsPID (firmware/common/debug_vars.h), listed in docs/dspid.md. */
#include "debug_vars.h"

#include "commands.h"
#include "control.h"
#include "heartbeat.h"
#include "pwm.h"
#include "timebase.h"
#include "uart1.h"

const debug_var_t debug_vars[] = {
    {"status", &mc_status.code, DBG_I16},
    {"id", &mc_port.id, DBG_U8},
    {"enabled", &control.enabled, DBG_U8},
    {"speed_ref", &control.speed_ref_mm_s, DBG_I16},
    {"ramp_ref", &control.ramp_ref_mm_s, DBG_I16},
    {"speed", &heartbeat_speed, DBG_I16},
    {"current", &control.current.ma, DBG_I16},
    {"counts", &heartbeat_odometry.counts, DBG_I32},
    {"pwm_duty", &pwm_duty, DBG_U16},
    {"hbridge", &hbridge_on, DBG_U8},
    {"hb_missed", &control.heartbeat_missed, DBG_U16},
    {"hb_lost", &control.heartbeat_lost, DBG_U8},
    {"hb_ms", &heartbeat_ms, DBG_U8},
    {"pid_out", &control.pid.out, DBG_I16},
    {"overload", &control.current.overload, DBG_U8},
    {"stopped", &control.stopped, DBG_U8},
    {"kvel", &heartbeat_meter.kvel, DBG_I32},
    {"kp", &control.kp, DBG_I16},
    {"ki", &control.ki, DBG_I16},
    {"kd", &control.kd, DBG_I16},
    {"tx_dropped", &uart1_tx_dropped, DBG_U16},
    {"rx_lost", &mc_port.q.lost, DBG_U8},
    {"rx_head", &mc_port.q.head, DBG_U8},
    {"rx_tail", &mc_port.q.tail, DBG_U8},
};

const uint8_t debug_var_count = (uint8_t)(sizeof debug_vars / sizeof debug_vars[0]);
