/* The named debug interface of dsODO (firmware/common/debug_vars.h), listed in docs/dsodo.md. */
#include "debug_vars.h"

#include "commands.h"
#include "i2c_slave.h"
#include "mc_bus.h"
#include "motors.h"
#include "robot.h"
#include "telemetry.h"
#include "timebase.h"

const debug_var_t debug_vars[] = {
    {"status", &odo_status.code, DBG_I16},
    {"motors_state", &motors_state, DBG_U8},
    {"mc1_ok", &motors[MC_RIGHT].ok, DBG_U8},
    {"mc2_ok", &motors[MC_LEFT].ok, DBG_U8},
    {"mc1_speed", &motors[MC_RIGHT].speed, DBG_I16},
    {"mc2_speed", &motors[MC_LEFT].speed, DBG_I16},
    {"mc1_setpoint", &motors[MC_RIGHT].sent, DBG_I16},
    {"mc2_setpoint", &motors[MC_LEFT].sent, DBG_I16},
    {"mc_timeouts", &mc_bus_timeouts, DBG_U16},
    {"poll_overruns", &motors_poll_overruns, DBG_U16},
    {"x_mm", &robot_x_mm, DBG_I16},
    {"y_mm", &robot_y_mm, DBG_I16},
    {"theta_d10", &robot_theta_d10, DBG_I16},
    {"cycles", &robot_cycles, DBG_U16},
    {"nav_mode", &robot_nav.mode, DBG_U8},
    {"vel_des", &robot_nav.vel_des, DBG_I16},
    {"theta_des", &robot_nav.theta_des, DBG_I16},
    {"arrived", &robot_nav.arrived, DBG_U8},
    {"angle_kp", &robot_nav.angle.kp, DBG_I16},
    {"angle_ki", &robot_nav.angle.ki, DBG_I16},
    {"angle_kd", &robot_nav.angle.kd, DBG_I16},
    {"dist_kp", &robot_nav.dist.kp, DBG_I16},
    {"dist_ki", &robot_nav.dist.ki, DBG_I16},
    {"dist_kd", &robot_nav.dist.kd, DBG_I16},
    {"seq_state", &robot_seq.state, DBG_U8},
    {"seq_pc", &robot_seq.pc, DBG_U8},
    {"obstacle", &robot_obstacle, DBG_U8},
    {"stream", &commands_stream_mode, DBG_U8},
    {"idle", &idle_percent, DBG_U8},
    {"uptime_ms", &timebase_uptime_ms, DBG_U32},
    {"mc1_state", &motors[MC_RIGHT].sup.state, DBG_U8},
    {"mc2_state", &motors[MC_LEFT].sup.state, DBG_U8},
    {"mc1_sup", &motors[MC_RIGHT].sup.flags, DBG_U8},
    {"mc2_sup", &motors[MC_LEFT].sup.flags, DBG_U8},
    {"mc1_stops", &motors[MC_RIGHT].sup.stops, DBG_U8},
    {"mc2_stops", &motors[MC_LEFT].sup.stops, DBG_U8},
    {"mc1_trips", &motors[MC_RIGHT].sup.trips, DBG_U8},
    {"mc2_trips", &motors[MC_LEFT].sup.trips, DBG_U8},
    {"wdt_longest", &timebase_wdt.longest, DBG_U8},
};

const uint8_t debug_var_count = (uint8_t)(sizeof debug_vars / sizeof debug_vars[0]);
