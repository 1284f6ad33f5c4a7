/*
 * The MCUs of a bench: each is a node shared object (firmware/vmcu/node_api.h) loaded from a
 * private in-memory copy, so two nodes of the same firmware have separate state, and run on
 * a coroutine of its own.
 */
#ifndef ENGINE_NODES_H
#define ENGINE_NODES_H

#include <stddef.h>
#include <stdint.h>

#include "coro.h"
#include "node_api.h"

#define NODE_NAME_MAX 32
#define NODE_PINS_MAX 32

struct engine;

typedef struct engine_node {
    struct engine *eng;
    unsigned index;
    char name[NODE_NAME_MAX];
    const vmcu_node_api_t *api;
    void *dl;
    int fd;
    coro_t coro;
    vmcu_node_env_t env;
    int dead;      /* trapped or hung: never resumed again */
    int exit_code; /* VMCU_EXIT_* when dead */
    uint32_t fcy;
    /* Output pin names seen in PIN events, numbered in order of appearance for the harness. */
    const char *pin_names[NODE_PINS_MAX];
    unsigned npins;
} engine_node_t;

/* Load a copy of the node object at `path`; err gets a message on failure (-1). */
int node_load(engine_node_t *n, const char *path, char *err, size_t errcap);
/* Build the device and board (power-on) with this Fcy (0: the board's). */
int node_init(engine_node_t *n, uint32_t fcy);
/* Run the node until every event at or before until_ns has happened (or it dies). */
void node_run(engine_node_t *n, uint64_t until_ns);
/* The number of an output pin name for the harness (its index in pin_names), or -1. */
int node_pin_number(engine_node_t *n, const char *name, int *is_new);
/* Unload (the coroutine must not be running). */
void node_unload(engine_node_t *n);

#endif /* ENGINE_NODES_H */
