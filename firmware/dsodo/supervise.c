#include "supervise.h"

void sup_init(sup_t *s)
{
    s->flags = 0;
    s->state = 0;
    s->stops = 0;
    s->trips = 0;
}

static uint8_t trip(sup_t *s, int16_t *report)
{
    s->flags = (uint8_t)((s->flags & (uint8_t)~(SUP_HOLD | SUP_RESEND)) | SUP_TRIPPED);
    if (s->trips != 0xFFu) {
        s->trips++;
    }
    *report = ST_CURRENT_OVERLOAD;
    return (uint8_t)(SUP_DO_HALT | SUP_DO_STOP_ROBOT);
}

uint8_t sup_on_state(sup_t *s, uint8_t state, int16_t *report)
{
    uint8_t act = 0;

    *report = ST_OK;
    s->state = state;
    if (state & PROTO_MC_STATE_ERROR) {
        act |= SUP_DO_READ_STATUS;
    }
    if (s->flags & SUP_REARMING) {
        return act;              /* the re-arming `W` has not reached it: the old trip */
    }
    if (s->flags & SUP_TRIPPED) {
        return act;              /* stays stopped, whatever else it says, until re-armed */
    }
    if (state & PROTO_MC_STATE_OVERLOAD) {
        return (uint8_t)(act | trip(s, report));
    }
    if (state & (PROTO_MC_STATE_STOPPED | PROTO_MC_STATE_HB_LOST)) {
        if (!(s->flags & SUP_RESEND)) {
            if (s->stops != 0xFFu) {
                s->stops++;      /* one event, however many polls it lasts */
            }
            *report = ST_HEARTBEAT_LOST;
        }
        s->flags |= SUP_RESEND;
    }
    if (state & PROTO_MC_STATE_HB_LOST) {
        s->flags |= SUP_HOLD;
        *report = ST_HEARTBEAT_LOST; /* a level: reported while it lasts */
    } else {
        s->flags &= (uint8_t)~SUP_HOLD;
    }
    return act;
}

uint8_t sup_on_status(sup_t *s, int16_t code)
{
    int16_t report;
    if (code == ST_CURRENT_OVERLOAD && !(s->flags & (SUP_TRIPPED | SUP_REARMING))) {
        /* the overload bit was already clear: a `W` re-armed the trip before dsODO saw it */
        return trip(s, &report);
    }
    return 0;
}

uint8_t sup_may_send(const sup_t *s)
{
    return (uint8_t)((s->flags & (SUP_TRIPPED | SUP_HOLD)) == 0);
}

uint8_t sup_must_send(const sup_t *s)
{
    return (uint8_t)((s->flags & (SUP_RESEND | SUP_REARMING)) != 0);
}

uint8_t sup_rearming(const sup_t *s)
{
    return (uint8_t)((s->flags & SUP_REARMING) != 0);
}

void sup_sent(sup_t *s)
{
    s->flags &= (uint8_t)~(SUP_RESEND | SUP_REARMING);
}

uint8_t sup_pausing(const sup_t *s)
{
    return (uint8_t)((s->flags & (SUP_TRIPPED | SUP_HOLD)) != 0);
}

void sup_rearm(sup_t *s)
{
    if (s->flags & SUP_TRIPPED) {
        s->flags = (uint8_t)((s->flags & (uint8_t)~SUP_TRIPPED) | SUP_REARMING);
    }
}

/* ------------------------------------------------------------------ the watchdog's gate */

void wdt_gate_init(wdt_gate_t *g)
{
    g->alive = 0;
    g->since = 0;
    g->longest = 0;
}

void wdt_gate_checkin(wdt_gate_t *g)
{
    g->alive = 1;                /* one byte: a single write, nothing to tear */
}

uint8_t wdt_gate_tick(wdt_gate_t *g)
{
    if (g->since != 0xFFu) {
        g->since++;
    }
    if (!g->alive) {
        return 0;
    }
    g->alive = 0;
    if (g->since > g->longest) {
        g->longest = g->since;
    }
    g->since = 0;
    return 1;
}
