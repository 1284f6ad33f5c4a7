/* The command tables of the two node kinds, built from the catalogue's X-macros. */
#ifndef NODE_TABLES_H
#define NODE_TABLES_H

#include "proto.h"

/* Look up a node kind by name ("mc", "supervisor"): its table and size, and the request data
 * its receiver keeps (rx_data_size; data_size may be NULL). Returns 0 if the name is unknown.
 * Handlers are NULL: the decoder validates, it does not execute. */
int node_table(const char *name, const proto_command_t **table, uint8_t *count,
               uint8_t *data_size);

#endif /* NODE_TABLES_H */
