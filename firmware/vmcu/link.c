/*
 * The stand-alone control-link driver: when Idle() reaches the horizon, the outputs logged so
 * far go out on stdout as frames followed by SYNC, and requests are read from stdin until the
 * next RUN_UNTIL (the codec is requests.c). A lock-step harness therefore exchanges exactly
 * one write each way per step.
 */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "link.h"
#include "periph.h"

static uint8_t ibuf[1 << 16];
static size_t ilen, ipos;
static uint64_t now_ns; /* the time last reported by SYNC */
/* How long to poll stdin before sleeping in the kernel: a lock-step harness answers within
 * microseconds, and a pipe wake-up costs tens of them. */
static uint64_t spin_ns = 50000;

static void flush_out(void)
{
    size_t olen;
    const uint8_t *obuf = vmcu_link_output(&olen);
    size_t off = 0;
    while (off < olen) {
        ssize_t n = write(STDOUT_FILENO, obuf + off, olen - off);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            exit(VMCU_EXIT_OK); /* the harness is gone */
        off += (size_t)n;
    }
    vmcu_link_output_clear();
}

static void put_u64(uint8_t type, uint64_t v)
{
    uint8_t p[8];
    for (unsigned i = 0; i < 8; i++)
        p[i] = (uint8_t)(v >> (8 * i));
    vmcu_link_put_frame(type, p, 8);
}

/* RUN_UNTIL and QUIT; returns 1 after RUN_UNTIL (run the firmware on). */
static int handle(uint8_t type, const uint8_t *p, size_t n)
{
    if (type == LINK_RUN_UNTIL && n == 8) {
        uint64_t ns = vmcu_le(p, 8);
        vmcu_time_t h = vmcu_ns_to_cycles_floor(ns);
        if (h < vmcu_now || ns < now_ns) {
            vmcu_link_error(LINK_ERR_PAST, "RUN_UNTIL before the current virtual time", NULL);
            return 0;
        }
        now_ns = ns;
        vmcu_run_until(h); /* floor: everything at or before ns happens in this run */
        return 1;
    }
    if (type == LINK_QUIT) {
        vmcu_link_put_frame(LINK_BYE, NULL, 0);
        flush_out();
        if (getenv("VMCU_STATS") != NULL)
            fprintf(stderr, "vmcu: %llu ns, %llu events, %llu ISR calls, %llu Idle() calls, "
                            "%llu SFR accesses\n",
                    (unsigned long long)now_ns, (unsigned long long)vmcu_stats.events,
                    (unsigned long long)vmcu_stats.isr_calls,
                    (unsigned long long)vmcu_stats.idle_calls,
                    (unsigned long long)vmcu_stats.sfr_accesses);
        exit(VMCU_EXIT_OK);
    }
    vmcu_link_request(type, p, n);
    return 0;
}

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

/* stdin is non-blocking: poll it for spin_ns, then wait in poll(). */
static ssize_t read_request(void)
{
    uint64_t until = spin_ns ? mono_ns() + spin_ns : 0;
    for (;;) {
        ssize_t r = read(STDIN_FILENO, ibuf + ilen, sizeof ibuf - ilen);
        if (r >= 0 || (errno != EAGAIN && errno != EWOULDBLOCK))
            return r;
        if (until == 0 || mono_ns() > until) {
            struct pollfd pfd = {.fd = STDIN_FILENO, .events = POLLIN};
            if (poll(&pfd, 1, -1) < 0 && errno != EINTR)
                return -1;
            until = spin_ns ? mono_ns() + spin_ns : 0;
        }
    }
}

/* Read requests until a RUN_UNTIL; answers go out before blocking again. */
static void serve(void)
{
    for (;;) {
        while (ilen - ipos >= 3) {
            size_t len = (size_t)vmcu_le(ibuf + ipos + 1, 2);
            if (ilen - ipos < 3 + len)
                break;
            uint8_t type = ibuf[ipos];
            const uint8_t *p = ibuf + ipos + 3;
            ipos += 3 + len;
            if (handle(type, p, len)) {
                flush_out();
                return;
            }
        }
        flush_out();
        if (ipos > 0) {
            memmove(ibuf, ibuf + ipos, ilen - ipos);
            ilen -= ipos;
            ipos = 0;
        }
        ssize_t r = read_request();
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            exit(VMCU_EXIT_OK); /* end of input: the harness has let go */
        ilen += (size_t)r;
    }
}

static void drain(void)
{
    size_t olen;
    vmcu_link_encode_events();
    vmcu_link_output(&olen);
    if (olen > (1u << 16))
        flush_out();
}

static int reached(void)
{
    vmcu_link_encode_events();
    put_u64(LINK_SYNC, now_ns);
    serve();
    return 1;
}

static void fatal(void)
{
    vmcu_link_encode_events();
    flush_out();
}

static const vmcu_driver_t link_driver = {.reached = reached, .fatal = fatal, .drain = drain};

void vmcu_link_start(const char *firmware)
{
    signal(SIGPIPE, SIG_IGN);
    fcntl(STDIN_FILENO, F_SETFL, fcntl(STDIN_FILENO, F_GETFL) | O_NONBLOCK);
    const char *spin = getenv("VMCU_SPIN_US");
    if (spin != NULL)
        spin_ns = strtoull(spin, NULL, 10) * 1000u;
    const char *dev = vmcu_device.tables->device;
    uint8_t hello[256];
    size_t n = 0;
    hello[n++] = (uint8_t)VMCU_LINK_VERSION;
    hello[n++] = (uint8_t)(VMCU_LINK_VERSION >> 8);
    for (unsigned i = 0; i < 4; i++)
        hello[n++] = (uint8_t)(vmcu_fcy >> (8 * i));
    n += (size_t)snprintf((char *)hello + n, sizeof hello - n, "%s%c%s%c%s", dev, 0, firmware, 0,
                          vmcu_board.name);
    vmcu_link_put_frame(LINK_HELLO, hello, n);
    flush_out();
    vmcu_driver = &link_driver;
}
