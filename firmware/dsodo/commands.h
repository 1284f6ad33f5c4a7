/*
 * The supervisor's commands (protocol/catalog.toml [nodes.supervisor], docs/dsodo.md
 * "Telemetry"), the same on UART2 and I2C: each port polls its own layers 2-3 and hands the
 * packets for this node to the same table; a reply goes back to the port the request came
 * from.
 */
#ifndef COMMANDS_H
#define COMMANDS_H

#include <stdint.h>

#include "proto.h"

#define TELEMETRY_PERIOD_MS 100u  /* continuous telemetry (`c` 1 / 2) */
/* The longest reply packet of the supervisor: '@' ID Cmd CmdLen, the longest fixed reply
 * (READ_MAP_ROW, 28 bytes), the checksum. The replies of any length are shorter: the version
 * (commands.c checks it) and an echo, whose data is at most what a port keeps. */
#define SUPERVISOR_REPLY_PACKET_MAX (SUPERVISOR_REPLY_LEN_MAX + 5u)
/* The longer of the continuous-telemetry records (`c` 1: an `A`, `c` 2: an `a` reply). */
#define STREAM_PACKET_MAX                                                                    \
    ((SUPERVISOR_READ_MEAN_REPLY_LEN > SUPERVISOR_READ_DETAIL_REPLY_LEN                      \
          ? SUPERVISOR_READ_MEAN_REPLY_LEN                                                   \
          : SUPERVISOR_READ_DETAIL_REPLY_LEN) + 5u)
#define RESET_REPEATS 3u          /* `*` resets only when received this many times in a row */

enum { STREAM_OFF = 0, STREAM_MEAN = 1, STREAM_DETAIL = 2 };

/* Where a reply goes: the port whose packet is being run. It encodes the packet (this node's
 * ID, cmd, data) straight into its transmit ring; 1 if the packet fitted whole. */
typedef uint8_t (*reply_sink_t)(uint8_t cmd, const uint8_t *data, uint8_t n);

extern proto_status_t odo_status;
extern const proto_command_t supervisor_commands[SUPERVISOR_COMMAND_COUNT];
extern uint8_t commands_stream_mode;
extern uint8_t commands_restart;   /* `*` three times: the main loop restarts the firmware */

void commands_init(void);
/* Replies of the packets run from now on go to this sink. */
void commands_set_sink(reply_sink_t sink);
/* Encode a reply (this node's ID, cmd) to the current sink; 1 if it was taken. */
uint8_t commands_reply(uint8_t cmd, const uint8_t *data, uint8_t n);
/* The continuous-telemetry record of the current mode, if any, to the current sink; 0 when
 * the sink had no room for it (the caller tries again). */
uint8_t commands_stream(void);

#endif /* COMMANDS_H */
