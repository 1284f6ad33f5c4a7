/*
 * The two ways of putting several MCUs on one virtual clock, side by side in their smallest
 * form (docs/engine.md, "Why one process"): the same node objects, the same inputs, the same
 * quantum loop, differing only in how the nodes are synchronised at each quantum boundary.
 *
 *   coro   one process; each node on a coroutine of its own (what the engine does)
 *   proc   one process per node; a barrier in shared memory at every quantum boundary
 *          (spinning briefly, then sleeping on a futex)
 *
 *   sync_proto MODE NODE.so NODES QUANTUM_NS SECONDS [zero|timed]
 *                                     prints "MODE nodes Q: x real time" (default zero-time)
 *
 * Every node runs the firmware free, its encoder turning at 120 counts per ms and a 1 ms
 * heartbeat on INT0, chip select and TX enable high: no data crosses between the nodes, so
 * what the figures compare is the cost of keeping them in step.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <linux/futex.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "coro.h"
#include "node_api.h"

#define MAX_NODES 8
#define MS 1000000ull
#define SPIN 20000 /* pause loops before sleeping: a quantum of work is ~10 us */

typedef struct {
    const vmcu_node_api_t *api;
    coro_t coro;
    vmcu_node_env_t env;
} pnode_t;

static coro_main_t main_ctx;
static pnode_t nodes[MAX_NODES];

static void on_yield(void *ctx)
{
    coro_yield(&main_ctx, &((pnode_t *)ctx)->coro);
}

static void on_died(void *ctx, int code)
{
    fprintf(stderr, "sync_proto: a node died (%d)\n", code);
    exit(1);
    (void)ctx;
}

static void entry(void *arg)
{
    ((pnode_t *)arg)->api->start();
}

/* A private copy of the object when it is loaded already (as the engine does). */
static const vmcu_node_api_t *load(const char *path)
{
    void *dl = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NOLOAD);
    if (dl != NULL) {
        dlclose(dl);
        int fd = memfd_create("node", MFD_CLOEXEC);
        FILE *f = fopen(path, "rb");
        char buf[1 << 16];
        size_t n;
        while (f != NULL && (n = fread(buf, 1, sizeof buf, f)) > 0)
            if (write(fd, buf, n) != (ssize_t)n)
                break;
        if (f != NULL)
            fclose(f);
        char p[64];
        snprintf(p, sizeof p, "/proc/self/fd/%d", fd);
        dl = dlopen(p, RTLD_NOW | RTLD_LOCAL);
    } else {
        dl = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    }
    if (dl == NULL) {
        fprintf(stderr, "sync_proto: %s\n", dlerror());
        exit(2);
    }
    return dlsym(dl, "vmcu_node");
}

static int timed; /* the time model of every node (docs/vmcu.md "Time") */

/* The TIMING request with the default cost table (docs/vmcu.md, "The per-MCU messages"). */
static void set_timing(pnode_t *n)
{
    static const uint16_t costs[7] = {4, 1, 1, 4, 3, 0, 0};
    uint8_t p[23] = {(uint8_t)timed};
    for (unsigned i = 0; i < 7; i++) {
        p[1 + 2 * i] = (uint8_t)costs[i];
        p[2 + 2 * i] = (uint8_t)(costs[i] >> 8);
    }
    n->api->request(0x0E, p, sizeof p);
}

static void setup(pnode_t *n, const char *path, uint64_t seconds_ns)
{
    n->api = load(path);
    n->env = (vmcu_node_env_t){.yield = on_yield, .died = on_died, .ctx = n};
    n->api->init(&n->env);
    set_timing(n);
    n->api->pin_preset(n->api->pin("cs"), 1);
    n->api->pin_preset(n->api->pin("txen"), 1);
    coro_init(&n->coro, 1u << 20, entry, n);
    n->api->run_until(0);
    coro_resume(&main_ctx, &n->coro); /* start-up, to the first Idle() */
    /* The heartbeat from the node's own periodic input; the encoder as one long segment. */
    uint8_t per[24 + 9];
    uint64_t v[3] = {MS - 20000, MS, 20000};
    memcpy(per, v, 24);
    memcpy(per + 24, "heartbeat", 9);
    n->api->request(0x04, per, sizeof per);
    uint64_t ms = seconds_ns / MS;
    n->api->encoder(0, 0, (int32_t)(120 * ms), ms * MS);
}

static void run_to(pnode_t *n, uint64_t t)
{
    n->api->run_until(t);
    coro_resume(&main_ctx, &n->coro);
    n->api->events_clear();
}

static double wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* ------------------------------------------------------------------ process per node */

typedef struct {
    _Atomic uint32_t arrived;
    _Atomic uint32_t generation; /* the futex word */
    _Atomic uint32_t sleepers;   /* wake only when someone sleeps */
} barrier_t;

static void futex(_Atomic uint32_t *addr, int op, uint32_t val)
{
    syscall(SYS_futex, addr, op, val, NULL, NULL, 0);
}

/* Everyone waits until all `count` have arrived (sense by generation). */
static void barrier_wait(barrier_t *b, uint32_t count)
{
    uint32_t gen = atomic_load(&b->generation);
    if (atomic_fetch_add(&b->arrived, 1) + 1 == count) {
        atomic_store(&b->arrived, 0);
        atomic_fetch_add(&b->generation, 1);
        if (atomic_load(&b->sleepers))
            futex(&b->generation, FUTEX_WAKE, INT32_MAX);
        return;
    }
    for (int i = 0; i < SPIN; i++) {
        if (atomic_load(&b->generation) != gen)
            return;
        __builtin_ia32_pause();
    }
    atomic_fetch_add(&b->sleepers, 1);
    while (atomic_load(&b->generation) == gen)
        futex(&b->generation, FUTEX_WAIT, gen);
    atomic_fetch_sub(&b->sleepers, 1);
}

static double run_proc(const char *path, unsigned count, uint64_t q, uint64_t end)
{
    barrier_t *b = mmap(NULL, sizeof *b, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS,
                        -1, 0);
    atomic_store(&b->arrived, 0);
    atomic_store(&b->generation, 0);
    pid_t pids[MAX_NODES];
    for (unsigned i = 0; i < count; i++) {
        pids[i] = fork();
        if (pids[i] == 0) {
            setup(&nodes[0], path, end);
            barrier_wait(b, count + 1); /* all set up: the parent starts the clock */
            for (uint64_t t = q; t <= end; t += q) {
                run_to(&nodes[0], t);
                barrier_wait(b, count);
            }
            _exit(0);
        }
    }
    barrier_wait(b, count + 1);
    double t0 = wall();
    for (unsigned i = 0; i < count; i++)
        waitpid(pids[i], NULL, 0);
    return wall() - t0;
}

/* ------------------------------------------------------------------ one process */

static double run_coro(const char *path, unsigned count, uint64_t q, uint64_t end)
{
    for (unsigned i = 0; i < count; i++)
        setup(&nodes[i], path, end);
    double t0 = wall();
    for (uint64_t t = q; t <= end; t += q)
        for (unsigned i = 0; i < count; i++)
            run_to(&nodes[i], t);
    return wall() - t0;
}

int main(int argc, char **argv)
{
    if (argc != 6 && !(argc == 7 && (strcmp(argv[6], "zero") == 0 ||
                                     strcmp(argv[6], "timed") == 0))) {
        fprintf(stderr, "usage: %s coro|proc NODE.so NODES QUANTUM_NS SECONDS [zero|timed]\n",
                argv[0]);
        return 2;
    }
    timed = argc == 7 && strcmp(argv[6], "timed") == 0;
    unsigned count = (unsigned)atoi(argv[3]);
    uint64_t q = strtoull(argv[4], NULL, 10);
    double seconds = atof(argv[5]);
    uint64_t end = (uint64_t)(seconds * 1e9) / MS * MS;
    if (count < 1 || count > MAX_NODES || q == 0 || end == 0) {
        fprintf(stderr, "sync_proto: 1..%d nodes, a quantum > 0, seconds >= 0.001\n",
                MAX_NODES);
        return 2;
    }
    int proc = strcmp(argv[1], "proc") == 0;
    double w = proc ? run_proc(argv[2], count, q, end) : run_coro(argv[2], count, q, end);
    printf("%s %u %llu: %.1f x real time (%.4f s)\n", proc ? "proc" : "coro", count,
           (unsigned long long)q, (double)end / 1e9 / w, w);
    return 0;
}
