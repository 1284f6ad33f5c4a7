/*
 * proto_decode: the firmware's own receiver (proto_rx_*, and proto_dispatch in node mode)
 * as a host program with the command line and the exact output of
 * `python -m protocol decode --json`, so that differential tests compare the two.
 *
 *   proto_decode --hex HEX [--node mc|supervisor --id C] [--json]   (blanks in HEX ignored)
 *   proto_decode [--timed] [--node mc|supervisor --id C] [--json] < input
 *
 * Exit status: 0 done, 2 bad command line or bad input, 1 I/O error.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "decode_session.h"
#include "event_writer.h"
#include "hex_text.h"
#include "node_tables.h"
#include "timed_input.h"

#define PROG "proto_decode"
#define READ_CHUNK (1u << 20)

static const char usage_text[] =
    "usage: " PROG " [--hex HEX | --timed] [--node mc|supervisor --id C] [--json]\n";

static const char help_text[] =
    "Decode dsNavCon packets with the firmware's receiver; one JSON line per event.\n"
    "  --hex HEX     decode these bytes (default: raw bytes from stdin)\n"
    "  --timed       stdin is JSON lines {\"t_us\": T, \"hex\": \"..\"} (1 ms ticks, timeouts)\n"
    "  --node KIND   act as a node (mc or supervisor): adds layer 4\n"
    "  --id C        the node's ID (one character, or 0xNN), required with --node\n"
    "  --json        accepted; the output is always JSON lines\n";

typedef struct {
    const char *hex;
    int timed;
    const char *node;
    const char *id;
    uint8_t id_byte;
} options_t;

static int usage_error(const char *fmt, const char *arg)
{
    fprintf(stderr, PROG ": ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\n%s", usage_text);
    return 2;
}

/* The node ID as `python -m protocol` reads it: one character up to U+00FF (so also a
 * two-byte UTF-8 Latin-1 letter), or 0xN / 0xNN for a byte that is not printable. */
static int parse_id(const char *text, uint8_t *id)
{
    const unsigned char *u = (const unsigned char *)text;
    size_t n = strlen(text);

    if (n == 1) {
        *id = u[0];
        return 1;
    }
    if (n == 2 && (u[0] == 0xc2 || u[0] == 0xc3) && (u[1] & 0xc0) == 0x80) {
        *id = (uint8_t)(((u[0] & 0x1f) << 6) | (u[1] & 0x3f));
        return 1;
    }
    if ((n == 3 || n == 4) && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
        int hi = hex_value(text[2]);
        int lo = (n == 4) ? hex_value(text[3]) : 0;

        if (hi >= 0 && lo >= 0) {
            *id = (uint8_t)((n == 4) ? (hi << 4) | lo : hi);
            return 1;
        }
    }
    return 0;
}

/* Match "--name VALUE" or "--name=VALUE"; *i moves past what was used. */
static int take_value(int argc, char **argv, int *i, const char *name, const char **value,
                      int *missing)
{
    size_t n = strlen(name);
    const char *a = argv[*i];

    if (strncmp(a, name, n) != 0) {
        return 0;
    }
    if (a[n] == '=') {
        *value = a + n + 1;
        return 1;
    }
    if (a[n] != '\0') {
        return 0;
    }
    if (*i + 1 >= argc) {
        *missing = 1;
        return 1;
    }
    *i += 1;
    *value = argv[*i];
    return 1;
}

static int parse_args(int argc, char **argv, options_t *o)
{
    int i;

    memset(o, 0, sizeof *o);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        int missing = 0;

        if (take_value(argc, argv, &i, "--hex", &o->hex, &missing) ||
            take_value(argc, argv, &i, "--node", &o->node, &missing) ||
            take_value(argc, argv, &i, "--id", &o->id, &missing)) {
            if (missing) {
                return usage_error("option %s needs a value", a);
            }
        } else if (strcmp(a, "--timed") == 0) {
            o->timed = 1;
        } else if (strcmp(a, "--json") == 0) {
            /* The only output format; accepted for the same command line as Python's. */
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            printf("%s%s", usage_text, help_text);
            exit(0);
        } else {
            return usage_error("unrecognised argument '%s'", a);
        }
    }
    if (o->hex != NULL && o->timed) {
        return usage_error("%s", "--hex and --timed cannot be used together");
    }
    if (o->node != NULL && o->id == NULL) {
        return usage_error("%s", "--node needs --id");
    }
    if (o->id != NULL && o->node == NULL) {
        return usage_error("%s", "--id needs --node");
    }
    if (o->id != NULL && !parse_id(o->id, &o->id_byte)) {
        return usage_error("--id must be one character or 0xNN, not '%s'", o->id);
    }
    return 0;
}

static void stdout_sink(void *ctx, const char *buf, size_t n)
{
    (void)ctx;
    while (n > 0) {
        ssize_t w = write(STDOUT_FILENO, buf, n);

        if (w < 0) {
            if (errno == EINTR) {
                continue;
            }
            fprintf(stderr, PROG ": write error: %s\n", strerror(errno));
            exit(1);
        }
        buf += w;
        n -= (size_t)w;
    }
}

/* read() that retries on EINTR; exits on an error. */
static size_t read_some(char *buf, size_t n)
{
    for (;;) {
        ssize_t r = read(STDIN_FILENO, buf, n);

        if (r >= 0) {
            return (size_t)r;
        }
        if (errno != EINTR) {
            fprintf(stderr, PROG ": read error: %s\n", strerror(errno));
            exit(1);
        }
    }
}

static void *alloc_or_die(void *p)
{
    if (p == NULL) {
        fprintf(stderr, PROG ": out of memory\n");
        exit(1);
    }
    return p;
}

static int run_hex(decode_session_t *s, const char *hex)
{
    size_t n = strlen(hex);
    uint8_t *bytes = alloc_or_die(malloc(n / 2 + 1));
    size_t where = 0;
    long got = hex_decode(hex, n, bytes, &where);

    if (got == -1) {
        fprintf(stderr, PROG ": --hex: non-hex character '%c' at position %lu\n", hex[where],
                (unsigned long)where);
        free(bytes);
        return 2;
    }
    if (got == -2) {
        fprintf(stderr, PROG ": --hex: odd number of hex digits (%lu)\n",
                (unsigned long)where);
        free(bytes);
        return 2;
    }
    decode_bytes(s, bytes, (size_t)got);
    free(bytes);
    return 0;
}

static int run_raw(decode_session_t *s)
{
    uint8_t *buf = alloc_or_die(malloc(READ_CHUNK));
    size_t n;

    while ((n = read_some((char *)buf, READ_CHUNK)) > 0) {
        decode_bytes(s, buf, n);
    }
    free(buf);
    return 0;
}

static int timed_fail(event_writer_t *w, unsigned long line_no, const char *msg)
{
    event_writer_flush(w);
    fprintf(stderr, PROG ": line %lu: %s\n", line_no, msg);
    return 2;
}

static int run_timed(decode_session_t *s, event_writer_t *w)
{
    size_t cap = READ_CHUNK;
    char *buf = alloc_or_die(malloc(cap));
    size_t len = 0;     /* bytes in buf */
    size_t start = 0;   /* start of the current line */
    size_t scanned = 0; /* buf[start..scanned) holds no newline */
    unsigned long line_no = 0;
    char err[256];
    int eof = 0;
    int rc = 0;

    for (;;) {
        char *nl;

        while ((nl = memchr(buf + scanned, '\n', len - scanned)) != NULL) {
            size_t end = (size_t)(nl - buf);

            line_no++;
            if (timed_line(s, buf + start, end - start, err, sizeof err) < 0) {
                rc = timed_fail(w, line_no, err);
                goto done;
            }
            start = end + 1;
            scanned = start;
        }
        scanned = len;
        if (eof) {
            if (start < len) {
                line_no++;
                if (timed_line(s, buf + start, len - start, err, sizeof err) < 0) {
                    rc = timed_fail(w, line_no, err);
                }
            }
            goto done;
        }
        if (start > 0) {
            memmove(buf, buf + start, len - start);
            len -= start;
            scanned -= start;
            start = 0;
        }
        if (cap - len < READ_CHUNK / 2) {
            cap *= 2;
            buf = alloc_or_die(realloc(buf, cap));
        }
        {
            size_t got = read_some(buf + len, cap - len);

            if (got == 0) {
                eof = 1;
            }
            len += got;
        }
    }
done:
    free(buf);
    return rc;
}

int main(int argc, char **argv)
{
    static event_writer_t writer;
    options_t o;
    decode_session_t s;
    const proto_command_t *table = NULL;
    uint8_t count = 0;
    uint8_t keep = PROTO_MAX_DATA;
    int rc = parse_args(argc, argv, &o);

    if (rc != 0) {
        return rc;
    }
    if (o.node != NULL && !node_table(o.node, &table, &count, &keep)) {
        return usage_error("--node must be mc or supervisor, not '%s'", o.node);
    }
    event_writer_init(&writer, stdout_sink, NULL, o.timed);
    decode_session_init(&s, &writer, table, count, o.id_byte, keep);

    if (o.hex != NULL) {
        rc = run_hex(&s, o.hex);
    } else if (o.timed) {
        rc = run_timed(&s, &writer);
    } else {
        rc = run_raw(&s);
    }
    event_writer_flush(&writer);
    return rc;
}
