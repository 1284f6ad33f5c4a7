/*
 * Timed inputs from outside the MCU: pin levels, periodic pulses (the heartbeat), analog
 * volts, board-emulation steps and plain wake-ups, kept in one heap ordered by (time, arrival)
 * and fired as one event source. Encoder motion and UART bytes have their own queues in
 * their models because they are streams, not single changes.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vmcu.h"

enum { IN_PIN = 1, IN_PULSE, IN_PERIODIC, IN_ANALOG, IN_CALL, IN_WAKE };

typedef struct {
    vmcu_time_t t;
    uint64_t seq;
    uint8_t kind;
    uint8_t level;
    uint32_t gen; /* IN_PULSE: generator generation, stale entries are skipped */
    vmcu_time_t period, width; /* IN_PERIODIC */
    vmcu_pin_t *pin;
    int ch;
    int32_t uv;
    void (*fn)(void *ctx);
    void *ctx;
} input_t;

#define MAX_GENS 8

static input_t *heap;
static size_t nheap, capheap;
static uint64_t seq;
static vmcu_source_t src;
int32_t vmcu_analog_uv[VMCU_AN_COUNT];
void (*vmcu_analog_before_change)(void);

static struct {
    vmcu_pin_t *pin;
    vmcu_time_t period, width;
    uint32_t gen;
} gens[MAX_GENS];

static int before(const input_t *a, const input_t *b)
{
    return a->t < b->t || (a->t == b->t && a->seq < b->seq);
}

static void sift_down(size_t i)
{
    for (;;) {
        size_t l = 2 * i + 1, r = l + 1, m = i;
        if (l < nheap && before(&heap[l], &heap[m]))
            m = l;
        if (r < nheap && before(&heap[r], &heap[m]))
            m = r;
        if (m == i)
            return;
        input_t tmp = heap[i];
        heap[i] = heap[m];
        heap[m] = tmp;
        i = m;
    }
}

static int push(input_t *in)
{
    if (in->t < vmcu_now)
        return -1;
    if (nheap == capheap) {
        size_t cap = capheap ? capheap * 2 : 256;
        input_t *p = realloc(heap, cap * sizeof *p);
        if (p == NULL)
            return -1;
        heap = p;
        capheap = cap;
    }
    in->seq = seq++;
    size_t i = nheap++;
    heap[i] = *in;
    while (i > 0 && before(&heap[i], &heap[(i - 1) / 2])) {
        input_t tmp = heap[i];
        heap[i] = heap[(i - 1) / 2];
        heap[(i - 1) / 2] = tmp;
        i = (i - 1) / 2;
    }
    vmcu_source_at(&src, heap[0].t);
    return 0;
}

static void apply(const input_t *in)
{
    switch (in->kind) {
    case IN_PIN:
        vmcu_pin_drive(in->pin, in->level);
        break;
    case IN_PULSE:
        for (unsigned g = 0; g < MAX_GENS; g++) {
            if (gens[g].pin != in->pin || gens[g].gen != in->gen || gens[g].period == 0)
                continue;
            vmcu_pin_drive(in->pin, 1);
            input_t low = {.t = in->t + gens[g].width, .kind = IN_PIN, .level = 0, .pin = in->pin};
            push(&low);
            input_t again = *in;
            again.t = in->t + gens[g].period;
            push(&again);
        }
        break;
    case IN_PERIODIC:
        for (unsigned g = 0; g < MAX_GENS; g++) {
            if (gens[g].pin != in->pin)
                continue;
            gens[g].gen++; /* the pulses queued by the previous setting go stale */
            gens[g].period = in->period;
            gens[g].width = in->width;
            if (in->period != 0) {
                input_t first = {.t = in->t, .kind = IN_PULSE, .pin = in->pin,
                                 .gen = gens[g].gen};
                push(&first);
            }
        }
        break;
    case IN_ANALOG:
        if (vmcu_analog_before_change != NULL)
            vmcu_analog_before_change();
        vmcu_analog_uv[in->ch] = in->uv;
        break;
    case IN_CALL:
        in->fn(in->ctx);
        break;
    default:
        break;
    }
}

static void fire(vmcu_source_t *s)
{
    while (nheap > 0 && heap[0].t <= vmcu_now) {
        input_t in = heap[0];
        heap[0] = heap[--nheap];
        sift_down(0);
        /* Set before applying: an input may reset the device, which does not come back. */
        vmcu_source_at(s, nheap ? heap[0].t : VMCU_NEVER);
        apply(&in);
    }
    vmcu_source_at(s, nheap ? heap[0].t : VMCU_NEVER);
}

void vmcu_inputs_reset(void)
{
    if (src.fire == NULL) {
        src.name = "inputs";
        src.fire = fire;
        src.world = 1;
        vmcu_source_add(&src);
    }
    nheap = 0;
    vmcu_source_at(&src, VMCU_NEVER);
    memset(gens, 0, sizeof gens);
    memset(vmcu_analog_uv, 0, sizeof vmcu_analog_uv);
}

int vmcu_input_pin(vmcu_time_t t, vmcu_pin_t *pin, int level)
{
    input_t in = {.t = t, .kind = IN_PIN, .level = (uint8_t)(level != 0), .pin = pin};
    return pin ? push(&in) : -1;
}

int vmcu_input_periodic(vmcu_time_t t, vmcu_pin_t *pin, vmcu_time_t period, vmcu_time_t width)
{
    if (pin == NULL || (period != 0 && (width == 0 || width >= period)))
        return -1;
    unsigned g, free_g = MAX_GENS;
    for (g = 0; g < MAX_GENS; g++) {
        if (gens[g].pin == pin)
            break;
        if (gens[g].pin == NULL && free_g == MAX_GENS)
            free_g = g;
    }
    if (g == MAX_GENS) {
        if (free_g == MAX_GENS)
            return -1;
        g = free_g;
        gens[g].pin = pin;
    }
    /* Takes effect at t: a stop at t and a restart later are two timed inputs. */
    input_t in = {.t = t, .kind = IN_PERIODIC, .pin = pin, .period = period, .width = width};
    return push(&in);
}

int vmcu_input_analog(vmcu_time_t t, int ch, int32_t uv)
{
    if (ch < 0 || ch >= VMCU_AN_COUNT)
        return -1;
    input_t in = {.t = t, .kind = IN_ANALOG, .ch = ch, .uv = uv};
    return push(&in);
}

int vmcu_input_call(vmcu_time_t t, void (*fn)(void *ctx), void *ctx)
{
    input_t in = {.t = t, .kind = IN_CALL, .fn = fn, .ctx = ctx};
    return push(&in);
}

int vmcu_input_wake(vmcu_time_t t)
{
    input_t in = {.t = t, .kind = IN_WAKE};
    return push(&in);
}
