/* Layer-4 tables for the decoder's node mode, straight from proto_catalog.h. */
#include "node_tables.h"

#include <stddef.h>
#include <string.h>

#define COMMAND_ROW(name, letter, req_len, reply_len) {(letter), (req_len), NULL},

static const proto_command_t mc_table[] = {MC_COMMANDS(COMMAND_ROW)};
static const proto_command_t supervisor_table[] = {SUPERVISOR_COMMANDS(COMMAND_ROW)};

int node_table(const char *name, const proto_command_t **table, uint8_t *count,
               uint8_t *data_size)
{
    uint8_t keep;

    if (strcmp(name, "mc") == 0) {
        *table = mc_table;
        *count = (uint8_t)(sizeof mc_table / sizeof mc_table[0]);
        keep = PROTO_MC_RX_DATA_SIZE;
    } else if (strcmp(name, "supervisor") == 0) {
        *table = supervisor_table;
        *count = (uint8_t)(sizeof supervisor_table / sizeof supervisor_table[0]);
        keep = PROTO_SUPERVISOR_RX_DATA_SIZE;
    } else {
        return 0;
    }
    if (data_size != NULL) {
        *data_size = keep;
    }
    return 1;
}
