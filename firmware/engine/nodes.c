#define _GNU_SOURCE /* memfd_create */
#include "nodes.h"

#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "engine.h"

/* Firmware code and the vmcu's models are shallow; sanitizers need more. */
#define NODE_STACK (1u << 20)

/* glibc loads a file once however often dlopen() is called with it: a private copy (an
 * anonymous in-memory file) per node gives each node its own data and bss. */
static int private_copy(const char *path, char *err, size_t errcap)
{
    int src = open(path, O_RDONLY | O_CLOEXEC);
    if (src < 0) {
        snprintf(err, errcap, "%s: %s", path, strerror(errno));
        return -1;
    }
    const char *base = strrchr(path, '/');
    int fd = memfd_create(base ? base + 1 : path, MFD_CLOEXEC);
    if (fd < 0) {
        snprintf(err, errcap, "memfd_create: %s", strerror(errno));
        close(src);
        return -1;
    }
    char buf[1 << 16];
    for (;;) {
        ssize_t r = read(src, buf, sizeof buf);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            snprintf(err, errcap, "%s: %s", path, strerror(errno));
            close(src);
            close(fd);
            return -1;
        }
        if (r == 0)
            break;
        for (ssize_t off = 0; off < r;) {
            ssize_t w = write(fd, buf + off, (size_t)(r - off));
            if (w < 0 && errno == EINTR)
                continue;
            if (w <= 0) {
                snprintf(err, errcap, "memfd write: %s", strerror(errno));
                close(src);
                close(fd);
                return -1;
            }
            off += w;
        }
    }
    close(src);
    return fd;
}

int node_load(engine_node_t *n, const char *path, char *err, size_t errcap)
{
    /* The first node of an object loads the file itself (profilers and debuggers then know
     * its symbols); the others load private copies. */
    char proc[64];
    const char *what = path;
    n->fd = -1;
    void *already = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NOLOAD);
    if (already != NULL) {
        dlclose(already);
        n->fd = private_copy(path, err, errcap);
        if (n->fd < 0)
            return -1;
        snprintf(proc, sizeof proc, "/proc/self/fd/%d", n->fd);
        what = proc;
    }
    n->dl = dlopen(what, RTLD_NOW | RTLD_LOCAL);
    if (n->dl == NULL) {
        snprintf(err, errcap, "%s: %s", path, dlerror());
        if (n->fd >= 0)
            close(n->fd);
        return -1;
    }
    n->api = dlsym(n->dl, "vmcu_node");
    if (n->api == NULL || n->api->abi != VMCU_NODE_ABI) {
        snprintf(err, errcap, "%s: not a vmcu node of ABI %d (built with firmware/vmcu/node.c?)",
                 path, VMCU_NODE_ABI);
        dlclose(n->dl);
        if (n->fd >= 0)
            close(n->fd);
        n->dl = NULL;
        return -1;
    }
    return 0;
}

static void on_yield(void *ctx)
{
    engine_node_t *n = ctx;
    coro_yield(&n->eng->main, &n->coro);
}

static void on_died(void *ctx, int code)
{
    engine_node_t *n = ctx;
    n->dead = 1;
    n->exit_code = code;
    coro_exit(&n->eng->main, &n->coro);
}

static void entry(void *arg)
{
    engine_node_t *n = arg;
    n->api->start(); /* returns only through on_died */
}

int node_init(engine_node_t *n, uint32_t fcy)
{
    n->env = (vmcu_node_env_t){.yield = on_yield, .died = on_died, .ctx = n, .fcy_hz = fcy};
    if (n->api->init(&n->env) != 0)
        return -1;
    n->fcy = n->api->fcy();
    return coro_init(&n->coro, NODE_STACK, entry, n);
}

void node_run(engine_node_t *n, uint64_t until_ns)
{
    if (n->dead)
        return;
    n->api->run_until(until_ns);
    coro_resume(&n->eng->main, &n->coro);
}

int node_pin_number(engine_node_t *n, const char *name, int *is_new)
{
    *is_new = 0;
    for (unsigned i = 0; i < n->npins; i++)
        if (n->pin_names[i] == name || strcmp(n->pin_names[i], name) == 0)
            return (int)i;
    if (n->npins == NODE_PINS_MAX)
        return -1;
    n->pin_names[n->npins] = name;
    *is_new = 1;
    return (int)n->npins++;
}

void node_unload(engine_node_t *n)
{
    coro_free(&n->coro);
    if (n->dl != NULL)
        dlclose(n->dl);
    if (n->fd >= 0)
        close(n->fd);
    n->dl = NULL;
    n->fd = -1;
}
