/*
 * Layer 4: look a packet for this node up in the node's command table. The table is a
 * short constant array (at most a few dozen letters), so a linear search costs less flash
 * than any index and runs once per packet, not per byte. A packet whose data did not all fit
 * the receiver's storage is never run: its command takes any length, and this node takes
 * less (buffer_overflow, as a CmdLen beyond max_rx_buff).
 */
#include <stddef.h>

#include "proto.h"

int8_t proto_dispatch(const proto_command_t *table, uint8_t count, const proto_rx_t *pkt)
{
    uint8_t i;

    for (i = 0; i < count; i++) {
        if (table[i].cmd != pkt->cmd) {
            continue;
        }
        if (table[i].req_len != PROTO_LEN_ANY && table[i].req_len != (int8_t)pkt->n) {
            return ST_PARSE_INCOMPLETE;
        }
        if (!proto_rx_whole(pkt)) {
            return ST_BUFFER_OVERFLOW; /* longer than this node keeps of a packet */
        }
        if (table[i].run != NULL) {
            table[i].run(pkt);
        }
        return ST_OK;
    }
    return ST_UNKNOWN_COMMAND;
}
