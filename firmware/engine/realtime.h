/* Real-time mode: the bench paced to wall time, bus 0's master end on a pty (realtime.c). */
#ifndef ENGINE_REALTIME_H
#define ENGINE_REALTIME_H

#include <stdio.h>

#include "engine.h"

/* Run until SIGINT/SIGTERM or until `out` (JSON lines) is gone; the exit status. */
int engine_realtime(engine_t *e, int use_pty, FILE *out);

#endif /* ENGINE_REALTIME_H */
