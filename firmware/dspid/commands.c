#include "commands.h"

#include "chip_select.h"
#include "control.h"
#include "heartbeat.h"
#include "uart1.h"
#include "version.h"

proto_port_t mc_port;
proto_status_t mc_status;

/* The port's layer-2 queue and its receiver's data, the catalogue's sizes for the mc
 * (rx_queue_size: 22 ms of line time at 57600 baud; rx_data_size: the longest request). */
static volatile uint16_t rx_entries[PROTO_MC_RX_QUEUE_SIZE];
static uint8_t rx_data[PROTO_MC_RX_DATA_SIZE];
typedef char rx_queue_size_ok[PROTO_QUEUE_SIZE_OK(PROTO_MC_RX_QUEUE_SIZE) ? 1 : -1];

#define DECLARE_HANDLER(name, letter, req_len, reply_len) \
    static void on_##name(const proto_rx_t *pkt);
MC_COMMANDS(DECLARE_HANDLER)

#define COMMAND_ENTRY(name, letter, req_len, reply_len) {letter, req_len, on_##name},
static const proto_command_t commands_run[MC_COMMAND_COUNT] = {MC_COMMANDS(COMMAND_ENTRY)};

#define CHECK_ONLY_ENTRY(name, letter, req_len, reply_len) {letter, req_len, 0},
static const proto_command_t commands_check_only[MC_COMMAND_COUNT] = {
    MC_COMMANDS(CHECK_ONLY_ENTRY)};

/* The version reply must fit one packet. */
typedef char version_fits_a_packet[(sizeof(DSPID_VERSION) - 1u <= PROTO_MAX_DATA) ? 1 : -1];

/* The port validates only until the controller is enabled, then runs the commands. */
static const proto_port_config_t port_check_only = {commands_check_only, MC_COMMAND_COUNT, 0,
                                                     &mc_status};
static const proto_port_config_t port_run = {commands_run, MC_COMMAND_COUNT, 0, &mc_status};

void commands_init(void)
{
    mc_status.code = ST_OK;
    proto_port_init(&mc_port, PROTO_STARTUP_ID, &port_check_only, rx_entries,
                    sizeof rx_entries / sizeof rx_entries[0], rx_data, sizeof rx_data);
}

void commands_enable(void)
{
    mc_port.cfg = &port_run;
}

/* A reply carries this controller's ID and the request's Cmd. */
static void reply(const proto_rx_t *pkt, const uint8_t *data, uint8_t n)
{
    uint8_t out[PROTO_MAX_PACKET];
    uint8_t len = proto_encode(out, mc_port.id, pkt->cmd, data, n);
    if (len != 0) {
        (void)uart1_send(out, len);
    }
}

static uint8_t id_assignable(uint8_t id)
{
    const char *p;
    for (p = PROTO_ASSIGNABLE_IDS; *p != '\0'; p++) {
        if ((uint8_t)*p == id) {
            return 1;
        }
    }
    return 0;
}

static void on_SET_ID(const proto_rx_t *pkt)
{
    /* both controllers start as PROTO_STARTUP_ID and hear the same packet: only the one the
     * supervisor selects takes the new ID. An ID outside the catalogue's set is ignored. */
    if (chip_select_asserted() && id_assignable(pkt->data[0])) {
        mc_port.id = pkt->data[0];
    }
}

static void on_SET_SPEED(const proto_rx_t *pkt)
{
    control_set_speed(proto_get_i16(pkt->data));
}

static void on_SET_SPEED_NO_REARM(const proto_rx_t *pkt)
{
    control_set_speed_no_rearm(proto_get_i16(pkt->data));
}

static void on_HALT(const proto_rx_t *pkt)
{
    (void)pkt;
    control_halt();
}

static void on_SET_GAINS(const proto_rx_t *pkt)
{
    control_set_gains(proto_get_i16(pkt->data), proto_get_i16(pkt->data + 2),
                      proto_get_i16(pkt->data + 4));
}

static void on_SET_KVEL(const proto_rx_t *pkt)
{
    int32_t kvel = proto_get_i32(pkt->data);
    if (kvel > 0) {
        heartbeat_set_kvel(kvel);  /* 0 or negative would divide by zero or flip the sign */
    }
}

static void on_READ_COUNTS(const proto_rx_t *pkt)
{
    uint8_t data[MC_READ_COUNTS_REPLY_LEN];
    proto_put_u32(data, (uint32_t)heartbeat_take_counts());
    reply(pkt, data, sizeof data);
}

static void on_READ_SPEED(const proto_rx_t *pkt)
{
    uint8_t data[MC_READ_SPEED_REPLY_LEN];
    proto_put_u16(data, (uint16_t)heartbeat_speed);
    reply(pkt, data, sizeof data);
}

static void on_READ_CURRENT(const proto_rx_t *pkt)
{
    uint8_t data[MC_READ_CURRENT_REPLY_LEN];
    proto_put_u16(data, (uint16_t)control.current.ma);
    reply(pkt, data, sizeof data);
}

static void on_READ_ALL(const proto_rx_t *pkt)
{
    uint8_t data[MC_READ_ALL_REPLY_LEN];
    proto_put_u16(data, (uint16_t)heartbeat_speed);
    proto_put_u16(data + 2, (uint16_t)control.current.ma);
    proto_put_u32(data + 4, (uint32_t)heartbeat_take_counts());
    reply(pkt, data, sizeof data);
}

/* The supervisor's poll: A's fields, then the state bits (the status stays latched). */
static void on_READ_ALL_STATE(const proto_rx_t *pkt)
{
    uint8_t data[MC_READ_ALL_STATE_REPLY_LEN];
    proto_put_u16(data, (uint16_t)heartbeat_speed);
    proto_put_u16(data + 2, (uint16_t)control.current.ma);
    proto_put_u32(data + 4, (uint32_t)heartbeat_take_counts());
    data[8] = control_state();
    reply(pkt, data, sizeof data);
}

static void on_READ_VERSION(const proto_rx_t *pkt)
{
    static const char version[] = DSPID_VERSION;
    reply(pkt, (const uint8_t *)version, (uint8_t)(sizeof version - 1u));
}

static void on_READ_STATUS(const proto_rx_t *pkt)
{
    uint8_t data[MC_READ_STATUS_REPLY_LEN];
    proto_put_u16(data, (uint16_t)proto_status_take(&mc_status));
    reply(pkt, data, sizeof data);
}
