/* GENERATED from protocol/catalog.toml by `python -m protocol.codegen`: do not edit. */
#ifndef PROTO_CATALOG_H
#define PROTO_CATALOG_H

#define PROTO_CATALOG_VERSION 1
#define PROTO_HEADER '@'
#define PROTO_MAX_RX_BUFF 64
#define PROTO_MAX_DATA 63
#define PROTO_MAX_PACKET 68
#define PROTO_RX_TIMEOUT_TICKS 5
#define PROTO_TICK_US 1000
#define PROTO_BROADCAST_ID '0'
#define PROTO_STARTUP_ID '9'
#define PROTO_SUPERVISOR_ID '1'
#define PROTO_ASSIGNABLE_IDS "12345678"
#define PROTO_BAUD 57600UL
#define PROTO_XTAL_HZ 7372800UL
#define PROTO_FCY_HZ 29491200UL
#define PROTO_SUPERVISOR_UART2_OFFSET (-100)
#define PROTO_SUPERVISOR_I2C_OFFSET (-200)
#define PROTO_SUPERVISOR_I2C_ADDRESS 0x22u
#define PROTO_HEARTBEAT_PERIOD_US 1000
#define PROTO_HEARTBEAT_LOST_MS 5
#define PROTO_MC_CURRENT_LIMIT_MA 2500
#define PROTO_MC_CURRENT_LIMIT_MS 500
#define PROTO_MC_TX_BUFFER_SIZE 256u
#define PROTO_MC_KP_DEFAULT 8000
#define PROTO_MC_KI_DEFAULT 100
#define PROTO_MC_KD_DEFAULT 0
#define PROTO_MC_KVEL_DEFAULT 74634L
#define PROTO_MC_STATE_ERROR 1u
#define PROTO_MC_STATE_HB_LOST 2u
#define PROTO_MC_STATE_OVERLOAD 4u
#define PROTO_MC_STATE_STOPPED 8u
#define PROTO_LEN_ANY (-1)

/* Status codes (latched in the node's status variable until read with 'e'). */
#define ST_OK (0)
#define ST_CHECKSUM (-1)
#define ST_TIMEOUT (-2)
#define ST_FRAMING (-3)
#define ST_OVERRUN (-4)
#define ST_OUT_OF_SEQUENCE (-5)
#define ST_UNKNOWN_COMMAND (-7)
#define ST_BUFFER_OVERFLOW (-8)
#define ST_PARSE_INCOMPLETE (-9)
#define ST_RX_QUEUE_OVERFLOW (-11)
#define ST_CONSTANTS_ERROR (-20)
#define ST_CURRENT_OVERLOAD (-30)
#define ST_HEARTBEAT_LOST (-40)

/* X-macro of every status: X(NAME, code, "name") */
#define PROTO_STATUSES(X) \
    X(OK, 0, "ok") \
    X(CHECKSUM, -1, "checksum") \
    X(TIMEOUT, -2, "timeout") \
    X(FRAMING, -3, "framing") \
    X(OVERRUN, -4, "overrun") \
    X(OUT_OF_SEQUENCE, -5, "out_of_sequence") \
    X(UNKNOWN_COMMAND, -7, "unknown_command") \
    X(BUFFER_OVERFLOW, -8, "buffer_overflow") \
    X(PARSE_INCOMPLETE, -9, "parse_incomplete") \
    X(RX_QUEUE_OVERFLOW, -11, "rx_queue_overflow") \
    X(CONSTANTS_ERROR, -20, "constants_error") \
    X(CURRENT_OVERLOAD, -30, "current_overload") \
    X(HEARTBEAT_LOST, -40, "heartbeat_lost") \
    /* end of PROTO_STATUSES */

/* Motor controller (dsPID, dsPIC30F4012): command letters and data lengths (bytes). */
#define MC_SET_ID_CMD 'I'
#define MC_SET_ID_REQ_LEN 1
#define MC_SET_ID_REPLY_LEN 0
#define MC_SET_SPEED_CMD 'W'
#define MC_SET_SPEED_REQ_LEN 2
#define MC_SET_SPEED_REPLY_LEN 0
#define MC_SET_SPEED_NO_REARM_CMD 'S'
#define MC_SET_SPEED_NO_REARM_REQ_LEN 2
#define MC_SET_SPEED_NO_REARM_REPLY_LEN 0
#define MC_HALT_CMD 'H'
#define MC_HALT_REQ_LEN 0
#define MC_HALT_REPLY_LEN 0
#define MC_SET_GAINS_CMD 'K'
#define MC_SET_GAINS_REQ_LEN 6
#define MC_SET_GAINS_REPLY_LEN 0
#define MC_SET_KVEL_CMD 'L'
#define MC_SET_KVEL_REQ_LEN 4
#define MC_SET_KVEL_REPLY_LEN 0
#define MC_READ_COUNTS_CMD 'P'
#define MC_READ_COUNTS_REQ_LEN 0
#define MC_READ_COUNTS_REPLY_LEN 4
#define MC_READ_SPEED_CMD 'V'
#define MC_READ_SPEED_REQ_LEN 0
#define MC_READ_SPEED_REPLY_LEN 2
#define MC_READ_CURRENT_CMD 'C'
#define MC_READ_CURRENT_REQ_LEN 0
#define MC_READ_CURRENT_REPLY_LEN 2
#define MC_READ_ALL_CMD 'A'
#define MC_READ_ALL_REQ_LEN 0
#define MC_READ_ALL_REPLY_LEN 8
#define MC_READ_ALL_STATE_CMD 'G'
#define MC_READ_ALL_STATE_REQ_LEN 0
#define MC_READ_ALL_STATE_REPLY_LEN 9
#define MC_READ_VERSION_CMD 'R'
#define MC_READ_VERSION_REQ_LEN 0
#define MC_READ_VERSION_REPLY_LEN PROTO_LEN_ANY
#define MC_READ_STATUS_CMD 'e'
#define MC_READ_STATUS_REQ_LEN 0
#define MC_READ_STATUS_REPLY_LEN 2

/* X-macro of every mc command: X(NAME, 'letter', request_len, reply_len) */
#define MC_COMMANDS(X) \
    X(SET_ID, 'I', 1, 0) \
    X(SET_SPEED, 'W', 2, 0) \
    X(SET_SPEED_NO_REARM, 'S', 2, 0) \
    X(HALT, 'H', 0, 0) \
    X(SET_GAINS, 'K', 6, 0) \
    X(SET_KVEL, 'L', 4, 0) \
    X(READ_COUNTS, 'P', 0, 4) \
    X(READ_SPEED, 'V', 0, 2) \
    X(READ_CURRENT, 'C', 0, 2) \
    X(READ_ALL, 'A', 0, 8) \
    X(READ_ALL_STATE, 'G', 0, 9) \
    X(READ_VERSION, 'R', 0, PROTO_LEN_ANY) \
    X(READ_STATUS, 'e', 0, 2) \
    /* end of MC_COMMANDS */
#define MC_COMMAND_COUNT 13
/* The longest fixed-length request and reply data of the mc (bytes). */
#define MC_REQ_LEN_MAX 6
#define MC_REPLY_LEN_MAX 9
/* Entries of each layer-2 RX queue of the mc (rx_queue_size), and the
 * request data its receivers keep (rx_data_size; more is buffer_overflow). */
#define PROTO_MC_RX_QUEUE_SIZE 128
#define PROTO_MC_RX_DATA_SIZE 6

/* Supervisor (dsODO, dsPIC30F3013): command letters and data lengths (bytes). */
#define SUPERVISOR_READ_MEAN_CMD 'A'
#define SUPERVISOR_READ_MEAN_REQ_LEN 0
#define SUPERVISOR_READ_MEAN_REPLY_LEN 11
#define SUPERVISOR_READ_DETAIL_CMD 'a'
#define SUPERVISOR_READ_DETAIL_REQ_LEN 0
#define SUPERVISOR_READ_DETAIL_REPLY_LEN 12
#define SUPERVISOR_SET_TELEMETRY_CMD 'c'
#define SUPERVISOR_SET_TELEMETRY_REQ_LEN 1
#define SUPERVISOR_SET_TELEMETRY_REPLY_LEN 0
#define SUPERVISOR_RUN_FREE_CMD 'S'
#define SUPERVISOR_RUN_FREE_REQ_LEN 2
#define SUPERVISOR_RUN_FREE_REPLY_LEN 0
#define SUPERVISOR_SET_HEADING_CMD 'O'
#define SUPERVISOR_SET_HEADING_REQ_LEN 2
#define SUPERVISOR_SET_HEADING_REPLY_LEN 0
#define SUPERVISOR_TURN_BY_CMD 'o'
#define SUPERVISOR_TURN_BY_REQ_LEN 2
#define SUPERVISOR_TURN_BY_REPLY_LEN 0
#define SUPERVISOR_GOTO_XY_CMD 'P'
#define SUPERVISOR_GOTO_XY_REQ_LEN 4
#define SUPERVISOR_GOTO_XY_REPLY_LEN 0
#define SUPERVISOR_GO_DISTANCE_CMD 'D'
#define SUPERVISOR_GO_DISTANCE_REQ_LEN 2
#define SUPERVISOR_GO_DISTANCE_REPLY_LEN 0
#define SUPERVISOR_SET_SPEED_GAINS_CMD 'K'
#define SUPERVISOR_SET_SPEED_GAINS_REQ_LEN 6
#define SUPERVISOR_SET_SPEED_GAINS_REPLY_LEN 0
#define SUPERVISOR_SET_ANGLE_GAINS_CMD 'k'
#define SUPERVISOR_SET_ANGLE_GAINS_REQ_LEN 6
#define SUPERVISOR_SET_ANGLE_GAINS_REPLY_LEN 0
#define SUPERVISOR_SET_DISTANCE_GAINS_CMD 'J'
#define SUPERVISOR_SET_DISTANCE_GAINS_REQ_LEN 6
#define SUPERVISOR_SET_DISTANCE_GAINS_REPLY_LEN 0
#define SUPERVISOR_SET_KVEL_CMD 'L'
#define SUPERVISOR_SET_KVEL_REQ_LEN 4
#define SUPERVISOR_SET_KVEL_REPLY_LEN 0
#define SUPERVISOR_SET_GEOMETRY_CMD 'M'
#define SUPERVISOR_SET_GEOMETRY_REQ_LEN 12
#define SUPERVISOR_SET_GEOMETRY_REPLY_LEN 0
#define SUPERVISOR_READ_MAP_ROW_CMD '$'
#define SUPERVISOR_READ_MAP_ROW_REQ_LEN 1
#define SUPERVISOR_READ_MAP_ROW_REPLY_LEN 28
#define SUPERVISOR_SET_STEP_CMD 's'
#define SUPERVISOR_SET_STEP_REQ_LEN 6
#define SUPERVISOR_SET_STEP_REPLY_LEN 0
#define SUPERVISOR_START_SEQUENCE_CMD '#'
#define SUPERVISOR_START_SEQUENCE_REQ_LEN 0
#define SUPERVISOR_START_SEQUENCE_REPLY_LEN 0
#define SUPERVISOR_READ_STATUS_CMD 'e'
#define SUPERVISOR_READ_STATUS_REQ_LEN 0
#define SUPERVISOR_READ_STATUS_REPLY_LEN 2
#define SUPERVISOR_READ_VERSION_CMD 'R'
#define SUPERVISOR_READ_VERSION_REQ_LEN 0
#define SUPERVISOR_READ_VERSION_REPLY_LEN PROTO_LEN_ANY
#define SUPERVISOR_ECHO_CMD 'z'
#define SUPERVISOR_ECHO_REQ_LEN PROTO_LEN_ANY
#define SUPERVISOR_ECHO_REPLY_LEN PROTO_LEN_ANY
#define SUPERVISOR_RESET_CMD '*'
#define SUPERVISOR_RESET_REQ_LEN 0
#define SUPERVISOR_RESET_REPLY_LEN 0

/* X-macro of every supervisor command: X(NAME, 'letter', request_len, reply_len) */
#define SUPERVISOR_COMMANDS(X) \
    X(READ_MEAN, 'A', 0, 11) \
    X(READ_DETAIL, 'a', 0, 12) \
    X(SET_TELEMETRY, 'c', 1, 0) \
    X(RUN_FREE, 'S', 2, 0) \
    X(SET_HEADING, 'O', 2, 0) \
    X(TURN_BY, 'o', 2, 0) \
    X(GOTO_XY, 'P', 4, 0) \
    X(GO_DISTANCE, 'D', 2, 0) \
    X(SET_SPEED_GAINS, 'K', 6, 0) \
    X(SET_ANGLE_GAINS, 'k', 6, 0) \
    X(SET_DISTANCE_GAINS, 'J', 6, 0) \
    X(SET_KVEL, 'L', 4, 0) \
    X(SET_GEOMETRY, 'M', 12, 0) \
    X(READ_MAP_ROW, '$', 1, 28) \
    X(SET_STEP, 's', 6, 0) \
    X(START_SEQUENCE, '#', 0, 0) \
    X(READ_STATUS, 'e', 0, 2) \
    X(READ_VERSION, 'R', 0, PROTO_LEN_ANY) \
    X(ECHO, 'z', PROTO_LEN_ANY, PROTO_LEN_ANY) \
    X(RESET, '*', 0, 0) \
    /* end of SUPERVISOR_COMMANDS */
#define SUPERVISOR_COMMAND_COUNT 20
/* The longest fixed-length request and reply data of the supervisor (bytes). */
#define SUPERVISOR_REQ_LEN_MAX 12
#define SUPERVISOR_REPLY_LEN_MAX 28
/* Entries of each layer-2 RX queue of the supervisor (rx_queue_size), and the
 * request data its receivers keep (rx_data_size; more is buffer_overflow). */
#define PROTO_SUPERVISOR_RX_QUEUE_SIZE 8
#define PROTO_SUPERVISOR_RX_DATA_SIZE 12

#endif /* PROTO_CATALOG_H */
