/*
 * Real-time mode (docs/engine.md, "Real-time mode"): the bench runs in 1 ms slices paced to
 * the wall clock, and the master's end of bus 0 is a pseudo-terminal, so an ordinary serial
 * program (miniterm, pyserial, a HIL suite's serial target) talks to the simulated board as to
 * a real one. Bytes written to the pty enter the down wire at the bus's rate in the slice
 * they arrived in; every byte the slaves put on the return wire is written to the pty once
 * it is complete. Pin changes of the nodes' observed outputs are JSON lines on stdout
 * ({"t_ns": ..., "pin": "led1", "value": "1"}, "node" added when the bench has several);
 * without a pty the return wire's bytes are JSON lines too. A pty cannot carry framing,
 * parity or break: the control link can. SIGINT/SIGTERM, or the reader of stdout going
 * away, end the mode with status 0.
 *
 * On a loaded host the process can fall behind the wall clock. A slice that runs more than
 * LATE_NS late is reported as {"t_ns": ..., "late_ns": ...} (when the lateness starts, when
 * it doubles, and every LATE_REPEAT_NS of virtual time while it lasts): bytes the pty
 * delivered meanwhile entered the wire at the slice they were read in, so pauses between
 * them may be shorter or longer than on the user's side by up to that lateness. SIGUSR1
 * asks for the clock now: {"t_ns": ..., "sync": n, "late_ns": ...} (n counts these answers,
 * late_ns is how late the process is at that moment, 0 when on time); a process stopped by
 * the host answers when it runs again, and then says how late it is. The first line (the
 * pty's) carries the process id to signal.
 */
#define _GNU_SOURCE /* ppoll, posix_openpt */
#include "realtime.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#define SLICE_NS 1000000u
#define LATE_NS 2000000u         /* a slice this late is reported */
#define LATE_REPEAT_NS 10000000u /* and again after this much virtual time while late */

static volatile sig_atomic_t stop, sync_wanted;
static unsigned long long syncs;
static int master = -1, slave = -1;
static struct timespec wall0;

static const char *const state_names[] = {"0", "1", "z", "driven"};

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static void on_sync(int sig)
{
    (void)sig;
    sync_wanted = 1;
}

static uint64_t wall_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)(ts.tv_sec - wall0.tv_sec) * 1000000000u + (uint64_t)ts.tv_nsec -
           (uint64_t)wall0.tv_nsec;
}

static int open_pty(FILE *out)
{
    master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) {
        perror("engine: posix_openpt");
        return -1;
    }
    const char *name = ptsname(master);
    if (name == NULL) {
        perror("engine: ptsname");
        return -1;
    }
    /* Keep the slave open ourselves: raw mode survives, and reads do not fail with EIO while
     * no user has it open. */
    slave = open(name, O_RDWR | O_NOCTTY);
    if (slave >= 0) {
        struct termios tio;
        if (tcgetattr(slave, &tio) == 0) {
            cfmakeraw(&tio);
            tcsetattr(slave, TCSANOW, &tio);
        }
    }
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    fprintf(out, "{\"pty\": \"%s\", \"pid\": %ld}\n", name, (long)getpid());
    fflush(out);
    return 0;
}

/* Bytes from the user's program onto the down wire, from now on. */
static void take_pty_input(engine_t *e, bus_t *b)
{
    uint8_t buf[512];
    for (;;) {
        ssize_t n = read(master, buf, sizeof buf);
        if (n <= 0)
            return;
        for (unsigned s = 0; s < b->nslaves; s++) {
            if (bus_slave_is_emu(b, s))
                continue; /* emulators sit on node-mastered buses, not on the pty's */
            engine_node_t *nd = &e->nodes[b->slave_node[s]];
            if (!nd->dead)
                nd->api->uart_rx(b->slave_uart[s], e->now, buf, NULL, (size_t)n, b->baud);
        }
    }
}

/* The slice's records: pins as JSON lines, return-wire bytes to the pty (or as JSON). */
static void emit(engine_t *e, FILE *out)
{
    const out_pin_t *pins = (const out_pin_t *)e->out.pins.buf;
    size_t npins = e->out.pins.len / sizeof *pins;
    for (size_t i = 0; i < npins; i++) {
        const engine_node_t *n = &e->nodes[pins[i].node];
        const char *pin = pins[i].pin < n->npins ? n->pin_names[pins[i].pin] : "?";
        if (e->nnodes > 1)
            fprintf(out, "{\"t_ns\": %llu, \"node\": \"%s\", \"pin\": \"%s\", \"value\": \"%s\"}\n",
                    (unsigned long long)pins[i].t, n->name, pin, state_names[pins[i].state & 3u]);
        else
            fprintf(out, "{\"t_ns\": %llu, \"pin\": \"%s\", \"value\": \"%s\"}\n",
                    (unsigned long long)pins[i].t, pin, state_names[pins[i].state & 3u]);
    }
    const out_uart_t *u = (const out_uart_t *)e->out.uart.buf;
    size_t nu = e->out.uart.len / sizeof *u;
    for (size_t i = 0; i < nu; i++) {
        if (u[i].bus != 0 || u[i].sender == BUS_MASTER_HOST)
            continue;
        if (master >= 0) {
            uint8_t byte = u[i].byte;
            if (write(master, &byte, 1) < 0 && errno != EAGAIN)
                perror("engine: pty write");
        } else {
            fprintf(out, "{\"t_ns\": %llu, \"uart\": 1, \"tx\": \"%02x\"}\n",
                    (unsigned long long)u[i].done, u[i].byte);
        }
    }
    e->out.pins.len = e->out.uart.len = e->out.pwm.len = e->out.plant.len = 0;
    e->out.host_pins.len = e->out.pose.len = e->out.frames.len = 0;
    /* stdout carries the pin events; once its reader is gone (EPIPE, SIGPIPE is ignored) no
     * one observes this board any more, so stop instead of running on as an orphan. */
    if (fflush(out) != 0 || ferror(out))
        stop = 1;
}

/* Keep time on a busy host: the process asks for nice REALTIME_NICE (or $HIL_REALTIME_NICE),
 * which the host grants to root or under RLIMIT_NICE; otherwise it stays at the priority it
 * was given, and its late reports show what that costs. Never lowers a priority given. */
#define REALTIME_NICE (-10)

static void raise_priority(void)
{
    const char *env = getenv("HIL_REALTIME_NICE");
    int want = env != NULL && *env != '\0' ? atoi(env) : REALTIME_NICE;
    errno = 0;
    int now = getpriority(PRIO_PROCESS, 0);
    if (errno == 0 && want < now)
        (void)setpriority(PRIO_PROCESS, 0, want);
}

/* How late the slice ending at `target` starts, at wall time `w`: reported beyond LATE_NS. */
static void report_lateness(const engine_t *e, uint64_t w, uint64_t target, FILE *out)
{
    static uint64_t reported_ns, reported_at;
    uint64_t late = w > target ? w - target : 0;
    if (late <= LATE_NS) {
        reported_ns = 0;
        return;
    }
    if (reported_ns == 0 || late >= 2 * reported_ns || e->now - reported_at >= LATE_REPEAT_NS) {
        fprintf(out, "{\"t_ns\": %llu, \"late_ns\": %llu}\n", (unsigned long long)e->now,
                (unsigned long long)late);
        reported_ns = late;
        reported_at = e->now;
    }
}

int engine_realtime(engine_t *e, int use_pty, FILE *out)
{
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);
    struct sigaction sa = {.sa_handler = on_sync}; /* no SA_RESTART: it ends ppoll's wait */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGUSR1, &sa, NULL);
    if (e->nbuses == 0 || e->buses[0].master != BUS_MASTER_HOST || e->has_host) {
        fprintf(stderr, "engine: real-time mode needs bus 0 with the harness as master and no "
                        "supervisor emulator (the pty takes its place)\n");
        return 2;
    }
    if (use_pty && open_pty(out) != 0)
        return 2;
    raise_priority();
    clock_gettime(CLOCK_MONOTONIC, &wall0);
    bus_t *b = &e->buses[0];
    emit(e, out);
    while (!stop && !e->died) {
        uint64_t target = e->now + SLICE_NS;
        /* Wait for the wall clock, waking early for pty input. */
        for (;;) {
            uint64_t w = wall_ns();
            if (w >= target || stop)
                break;
            uint64_t left = target - w;
            struct timespec ts = {(time_t)(left / 1000000000u), (long)(left % 1000000000u)};
            struct pollfd pfd = {.fd = master, .events = POLLIN};
            int r = ppoll(&pfd, master >= 0 ? 1 : 0, &ts, NULL);
            if ((r > 0 && (pfd.revents & POLLIN)) || sync_wanted)
                break;
        }
        uint64_t w = wall_ns();
        report_lateness(e, w, target, out);
        if (sync_wanted) {
            sync_wanted = 0;
            fprintf(out, "{\"t_ns\": %llu, \"sync\": %llu, \"late_ns\": %llu}\n",
                    (unsigned long long)e->now, ++syncs,
                    (unsigned long long)(w > target ? w - target : 0));
            fflush(out);
        }
        if (master >= 0)
            take_pty_input(e, b);
        engine_run(e, target, 0);
        emit(e, out);
    }
    return 0;
}
