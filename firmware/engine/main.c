/*
 * build/host/engine: the bench engine (docs/engine.md). Its control link is on stdin/stdout;
 * the harness (hil/engine/) describes the bench, starts it and drives it.
 */
#include <stdio.h>
#include <string.h>

#include "elink.h"

static engine_t engine;

int main(int argc, char **argv)
{
    if (argc > 1) {
        fprintf(stderr,
                "usage: %s\n"
                "The dsNavCon bench engine: several virtual dsPIC30Fs on one virtual clock with\n"
                "their wiring, plants, heartbeat and supervisor emulator. It is driven by the\n"
                "harness over its control link on stdin/stdout (version %d, docs/engine.md).\n",
                argv[0], ENGINE_LINK_VERSION);
        return strcmp(argv[1], "--help") == 0 ? 0 : 2;
    }
    return elink_serve(&engine);
}
