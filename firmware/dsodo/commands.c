#include "commands.h"

#include "motors.h"
#include "robot.h"
#include "timebase.h"
#include "version.h"

proto_status_t odo_status;
uint8_t commands_stream_mode;
uint8_t commands_restart;

static reply_sink_t sink;
static uint8_t stars;              /* consecutive `*` packets */

#define DECLARE_HANDLER(name, letter, req_len, reply_len) \
    static void on_##name(const proto_rx_t *pkt);
SUPERVISOR_COMMANDS(DECLARE_HANDLER)

#define COMMAND_ENTRY(name, letter, req_len, reply_len) {letter, req_len, on_##name},
const proto_command_t supervisor_commands[SUPERVISOR_COMMAND_COUNT] = {
    SUPERVISOR_COMMANDS(COMMAND_ENTRY)};

/* The replies of any length fit the ports' rings (SUPERVISOR_REPLY_PACKET_MAX). */
typedef char version_fits_a_ring[(sizeof(DSODO_VERSION) - 1u <= SUPERVISOR_REPLY_LEN_MAX) ? 1 : -1];
typedef char echo_fits_a_ring[(PROTO_SUPERVISOR_RX_DATA_SIZE <= SUPERVISOR_REPLY_LEN_MAX) ? 1 : -1];

void commands_init(void)
{
    odo_status.code = ST_OK;
    commands_stream_mode = STREAM_OFF;
    commands_restart = 0;
    stars = 0;
    sink = 0;
}

void commands_set_sink(reply_sink_t s)
{
    sink = s;
}

uint8_t commands_reply(uint8_t cmd, const uint8_t *data, uint8_t n)
{
    return sink != 0 ? sink(cmd, data, n) : 0u;
}

/* Every command but `*` breaks a run of `*`. */
static void not_a_star(void)
{
    stars = 0;
}

/* ------------------------------------------------------------------ readings */

static uint8_t reply_mean(uint8_t cmd)
{
    uint8_t d[SUPERVISOR_READ_MEAN_REPLY_LEN];
    int16_t vmean = (int16_t)(((int32_t)motors[MC_RIGHT].speed + motors[MC_LEFT].speed) / 2);
    int32_t ctotal = (int32_t)motors[MC_RIGHT].current + motors[MC_LEFT].current;
    if (ctotal > 32767L) {
        ctotal = 32767L;
    } else if (ctotal < -32768L) {
        ctotal = -32768L;
    }
    proto_put_u16(d, (uint16_t)vmean);
    proto_put_u16(d + 2, (uint16_t)(int16_t)ctotal);
    proto_put_u16(d + 4, (uint16_t)robot_x_mm);
    proto_put_u16(d + 6, (uint16_t)robot_y_mm);
    proto_put_u16(d + 8, (uint16_t)robot_theta_d10);
    d[10] = idle_percent;
    return commands_reply(cmd, d, sizeof d);
}

static uint8_t reply_detail(uint8_t cmd)
{
    uint8_t d[SUPERVISOR_READ_DETAIL_REPLY_LEN];
    proto_put_u16(d, (uint16_t)motors[MC_RIGHT].speed);
    proto_put_u16(d + 2, (uint16_t)motors[MC_RIGHT].current);
    proto_put_u16(d + 4, (uint16_t)motors[MC_LEFT].speed);
    proto_put_u16(d + 6, (uint16_t)motors[MC_LEFT].current);
    proto_put_u16(d + 8, (uint16_t)robot_pulses_r);
    proto_put_u16(d + 10, (uint16_t)robot_pulses_l);
    return commands_reply(cmd, d, sizeof d);
}

uint8_t commands_stream(void)
{
    if (commands_stream_mode == STREAM_MEAN) {
        return reply_mean(SUPERVISOR_READ_MEAN_CMD);
    }
    if (commands_stream_mode == STREAM_DETAIL) {
        return reply_detail(SUPERVISOR_READ_DETAIL_CMD);
    }
    return 1;
}

static void on_READ_MEAN(const proto_rx_t *pkt)
{
    not_a_star();
    (void)reply_mean(pkt->cmd);
}

static void on_READ_DETAIL(const proto_rx_t *pkt)
{
    not_a_star();
    (void)reply_detail(pkt->cmd);
}

static void on_SET_TELEMETRY(const proto_rx_t *pkt)
{
    not_a_star();
    if (pkt->data[0] <= STREAM_DETAIL) {
        commands_stream_mode = pkt->data[0];
    } else {
        proto_status_set(&odo_status, ST_PARSE_INCOMPLETE);
    }
}

/* ------------------------------------------------------------------ navigation */

/* A manual navigation command takes over from a running sequence (or one about to start). It
 * is also the deliberate re-arm of a controller whose overload tripped (docs/dsodo.md
 * "Supervising the controllers"): its next setpoint goes with a `W`, which re-arms its guard. */
static void manual(void)
{
    not_a_star();
    motors_rearm();
    robot_start_pending = 0;
    if (robot_seq.state == SEQ_RUNNING || robot_seq.state == SEQ_BLOCKED) {
        seq_abort(&robot_seq, &robot_nav);
    }
}

static void on_RUN_FREE(const proto_rx_t *pkt)
{
    manual();
    nav_free_run(&robot_nav, proto_get_i16(pkt->data));
}

/* A heading for a robot that stands still: mode A at speed 0, i.e. a pivot in place. */
static void heading_mode(void)
{
    if (robot_nav.mode == NAV_STOP) {
        nav_free_run(&robot_nav, 0);
    }
}

/* A packet's degrees (any int16, the catalogue's -359..359 is not enforced) in tenths,
 * reduced to -1800..1799. The multiply is 32-bit: an int16_t times 10 overflows the dsPIC's
 * 16-bit int beyond +-3276 degrees, and the tenths would not fit an int16_t either. */
static int16_t packet_deg_to_d10(const uint8_t *data)
{
    return nav_wrap_d10((int32_t)proto_get_i16(data) * 10L);
}

static void on_SET_HEADING(const proto_rx_t *pkt)
{
    manual();
    heading_mode();
    nav_set_heading(&robot_nav, packet_deg_to_d10(pkt->data));
}

static void on_TURN_BY(const proto_rx_t *pkt)
{
    manual();
    heading_mode();
    nav_turn_by(&robot_nav, packet_deg_to_d10(pkt->data));
}

static void on_GOTO_XY(const proto_rx_t *pkt)
{
    manual();
    nav_goto(&robot_nav, (float)proto_get_i16(pkt->data), (float)proto_get_i16(pkt->data + 2));
}

static void on_GO_DISTANCE(const proto_rx_t *pkt)
{
    manual();
    nav_polar(&robot_nav, &robot_odo, proto_get_i16(pkt->data));
}

/* ------------------------------------------------------------------ constants */

static void on_SET_SPEED_GAINS(const proto_rx_t *pkt)
{
    not_a_star();
    (void)motors_broadcast(MC_SET_GAINS_CMD, pkt->data, MC_SET_GAINS_REQ_LEN);
}

static void on_SET_KVEL(const proto_rx_t *pkt)
{
    not_a_star();
    (void)motors_broadcast(MC_SET_KVEL_CMD, pkt->data, MC_SET_KVEL_REQ_LEN);
}

static uint8_t gains_valid(const proto_rx_t *pkt)
{
    return proto_get_i16(pkt->data) >= 0 && proto_get_i16(pkt->data + 2) >= 0 &&
           proto_get_i16(pkt->data + 4) >= 0;
}

static void on_SET_ANGLE_GAINS(const proto_rx_t *pkt)
{
    not_a_star();
    if (!gains_valid(pkt)) {
        proto_status_set(&odo_status, ST_PARSE_INCOMPLETE);
        return;
    }
    robot_nav.angle.kp = proto_get_i16(pkt->data);
    robot_nav.angle.ki = proto_get_i16(pkt->data + 2);
    robot_nav.angle.kd = proto_get_i16(pkt->data + 4);
    nav_pid_reset(&robot_nav.angle);
}

static void on_SET_DISTANCE_GAINS(const proto_rx_t *pkt)
{
    not_a_star();
    if (!gains_valid(pkt)) {
        proto_status_set(&odo_status, ST_PARSE_INCOMPLETE);
        return;
    }
    robot_nav.dist.kp = proto_get_i16(pkt->data);
    robot_nav.dist.ki = proto_get_i16(pkt->data + 2);
    robot_nav.dist.kd = proto_get_i16(pkt->data + 4);
    nav_pid_reset(&robot_nav.dist);
}

static void on_SET_GEOMETRY(const proto_rx_t *pkt)
{
    int32_t axle = proto_get_i32(pkt->data);
    int32_t ksp_r = proto_get_i32(pkt->data + 4);
    int32_t ksp_l = proto_get_i32(pkt->data + 8);
    not_a_star();
    if (axle <= 0 || ksp_r <= 0 || ksp_l <= 0) {
        proto_status_set(&odo_status, ST_PARSE_INCOMPLETE);
        return;
    }
    robot_set_geometry(axle, ksp_r, ksp_l);
}

/* ------------------------------------------------------------------ map, sequencer */

static void on_READ_MAP_ROW(const proto_rx_t *pkt)
{
    uint8_t d[SUPERVISOR_READ_MAP_ROW_REPLY_LEN];
    not_a_star();
    if (pkt->data[0] >= MAP_SIZE) {
        proto_status_set(&odo_status, ST_PARSE_INCOMPLETE);
        return;
    }
    d[0] = pkt->data[0];
    map_shift(&robot_map, &d[1], &d[2]);
    map_row(&robot_map, pkt->data[0], d + 3);
    (void)commands_reply(pkt->cmd, d, sizeof d);
}

static void on_SET_STEP(const proto_rx_t *pkt)
{
    not_a_star();
    if (seq_store(&robot_seq, pkt->data[0], pkt->data[1], proto_get_i16(pkt->data + 2),
                  proto_get_i16(pkt->data + 4)) != 0) {
        proto_status_set(&odo_status, ST_PARSE_INCOMPLETE);
    }
}

static void on_START_SEQUENCE(const proto_rx_t *pkt)
{
    (void)pkt;
    not_a_star();
    motors_rearm();              /* as a manual command: the operator's deliberate start */
    robot_start_pending = 1;     /* robot_cycle starts it */
}

/* ------------------------------------------------------------------ housekeeping */

static void on_READ_STATUS(const proto_rx_t *pkt)
{
    uint8_t d[SUPERVISOR_READ_STATUS_REPLY_LEN];
    not_a_star();
    proto_put_u16(d, (uint16_t)proto_status_take(&odo_status));
    (void)commands_reply(pkt->cmd, d, sizeof d);
}

static void on_READ_VERSION(const proto_rx_t *pkt)
{
    static const char version[] = DSODO_VERSION;
    not_a_star();
    (void)commands_reply(pkt->cmd, (const uint8_t *)version, (uint8_t)(sizeof version - 1u));
}

static void on_ECHO(const proto_rx_t *pkt)
{
    not_a_star();
    (void)commands_reply(pkt->cmd, pkt->data, pkt->n); /* n <= rx_data_size: proto_dispatch */
}

static void on_RESET(const proto_rx_t *pkt)
{
    (void)pkt;
    if (++stars >= RESET_REPEATS) {
        stars = 0;
        commands_restart = 1;
    }
}
