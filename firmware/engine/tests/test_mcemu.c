/* The motor-controller emulator alone (firmware/engine/mcemu.c): fed with timed pin edges and
 * down-wire bytes as the engine feeds it, its replies and TX-pin changes captured. Run by
 * test_engine's main. */
#include <math.h>
#include <string.h>

#include "mcemu.h"
#include "test_mcemu.h"
#include "unit_test.h"
#include "proto_catalog.h"

#define MS 1000000ull
#define BAUD PROTO_BAUD
#define FRAME_NS(k) ((uint64_t)(k) * 10u * 1000000000u / BAUD)

/* ------------------------------------------------------------------ capture */

static bus_byte_t sent[1024];
static unsigned nsent;
static struct {
    uint64_t t;
    int driven;
} drives[64];
static unsigned ndrives;

static void cap_byte(void *ctx, mcemu_t *m, const bus_byte_t *b)
{
    (void)ctx;
    (void)m;
    if (nsent < sizeof sent / sizeof sent[0])
        sent[nsent++] = *b;
}

static void cap_drive(void *ctx, mcemu_t *m, uint64_t t, int driven)
{
    (void)ctx;
    (void)m;
    if (ndrives < sizeof drives / sizeof drives[0]) {
        drives[ndrives].t = t;
        drives[ndrives].driven = driven;
        ndrives++;
    }
}

static mcemu_t emu;

/* The heartbeat: a 20 us pulse rising at k ms + 0.5 ms for every k from hb_fed to hb_to,
 * fed a little ahead of each advance as the engine feeds a quantum's inputs (the input
 * queue is bounded). */
static uint64_t hb_to, hb_fed;

/* A fresh emulator at power-on; the capture emptied. */
static mcemu_t *fresh(void)
{
    mcemu_params_t p;
    mcemu_default_params(&p, BAUD);
    mcemu_out_t out = {.byte = cap_byte, .drive = cap_drive, .note = NULL, .ctx = NULL};
    mcemu_init(&emu, "mc", &p, &out);
    hb_to = hb_fed = 0;
    nsent = 0;
    ndrives = 0;
    return &emu;
}

/* A packet on the down wire from t, back to back at the bus rate; the time its last byte is
 * in. */
static uint64_t send_packet(mcemu_t *m, uint64_t t, uint8_t id, uint8_t cmd, const uint8_t *data,
                            uint8_t n)
{
    uint8_t pkt[PROTO_MAX_PACKET];
    uint8_t len = proto_encode(pkt, id, cmd, data, n);
    for (uint8_t k = 0; k < len; k++)
        mcemu_byte(m, t + FRAME_NS(k), t + FRAME_NS(k + 1), pkt[k], 0);
    return t + FRAME_NS(len);
}

static void heartbeats(mcemu_t *m, uint64_t from, uint64_t to)
{
    (void)m;
    hb_to = to;
    hb_fed = from;
}

static void advance(mcemu_t *m, uint64_t to)
{
    for (; hb_fed < hb_to && hb_fed <= to; hb_fed += MS) {
        mcemu_pin(m, MCEMU_IN_HEARTBEAT, hb_fed + 500000, 1);
        mcemu_pin(m, MCEMU_IN_HEARTBEAT, hb_fed + 520000, 0);
        mcemu_advance(m, hb_fed);
    }
    mcemu_advance(m, to);
}

/* Chip select high at t: the emulator is enabled, as dsPID after its CN5 wait. */
static void select_at(mcemu_t *m, uint64_t t, int level)
{
    mcemu_pin(m, MCEMU_IN_CS, t, level);
}

/* The reply captured from index `from`: framed with the firmware's receiver; 1 if whole. The
 * data of the last reply framed (the tests look at one at a time). */
static uint8_t framed_data[PROTO_MAX_DATA];

static int framed(unsigned from, proto_rx_t *rx)
{
    proto_rx_setup(rx, framed_data, sizeof framed_data);
    for (unsigned i = from; i < nsent; i++) {
        int r = proto_rx_byte(rx, sent[i].byte);
        if (r == PROTO_RX_PACKET)
            return 1;
        if (r < 0)
            return r;
    }
    return 0;
}

static int32_t reply_i32(const proto_rx_t *rx, unsigned at)
{
    return proto_get_i32(rx->data + at);
}

/* ------------------------------------------------------------------ the ID */

static void test_commands_wait_for_the_chip_select_and_i_needs_it_high(void)
{
    mcemu_t *m = fresh();
    uint8_t one = '1';
    /* not enabled yet: the `I` is framed but not run, no `R` answered */
    uint64_t t = send_packet(m, 1 * MS, '9', 'I', &one, 1);
    mcemu_pin(m, MCEMU_IN_TXEN, 1 * MS, 1);
    t = send_packet(m, t, '9', 'R', NULL, 0);
    advance(m, 10 * MS);
    CHECK_EQ(m->id, '9');
    CHECK_EQ(nsent, 0);
    CHECK_EQ(ndrives, 0); /* the TX pin stays three-state before the enable */
    /* selected: enabled, and an `I` while selected takes */
    select_at(m, 11 * MS, 1);
    send_packet(m, 12 * MS, '9', 'I', &one, 1);
    advance(m, 14 * MS);
    CHECK_EQ(m->id, '1');
    CHECK_EQ(ndrives, 1); /* TX enable was high already: it drives from the enable on */
    CHECK_EQ(drives[0].t, 11 * MS);
    /* deselected: a further `I` is ignored, and an ID outside the assignable set too */
    select_at(m, 15 * MS, 0);
    uint8_t two = '2';
    send_packet(m, 16 * MS, '1', 'I', &two, 1);
    select_at(m, 20 * MS, 1);
    uint8_t zero = '0';
    send_packet(m, 21 * MS, '1', 'I', &zero, 1);
    advance(m, 30 * MS);
    CHECK_EQ(m->id, '1');
}

/* ------------------------------------------------------------------ replies on the wire */

static void test_a_reply_waits_for_the_tx_enable_then_goes_back_to_back(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    uint64_t done = send_packet(m, 1 * MS, '9', 'R', NULL, 0);
    advance(m, 5 * MS);
    CHECK_EQ(nsent, 0); /* queued: the TX enable is low */
    mcemu_pin(m, MCEMU_IN_TXEN, 6 * MS, 1);
    advance(m, 6 * MS + 100);
    CHECK_EQ(nsent, 1); /* only the byte that has started by the horizon */
    CHECK_EQ(sent[0].start, 6 * MS);
    advance(m, 20 * MS);
    proto_rx_t rx;
    CHECK_EQ(framed(0, &rx), 1);
    CHECK_EQ(rx.id, '9');
    CHECK_EQ(rx.cmd, 'R');
    CHECK_MEM(rx.data, rx.n, "mcemu 1.0.0 engine", 18);
    for (unsigned i = 0; i < nsent; i++) {
        CHECK_EQ(sent[i].start, 6 * MS + FRAME_NS(i));
        CHECK_EQ(sent[i].done, 6 * MS + FRAME_NS(i + 1));
        CHECK_EQ(sent[i].baud, BAUD);
    }
    CHECK(done < 6 * MS);
}

static void test_with_the_enable_up_the_reply_starts_a_latency_after_the_request(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    mcemu_pin(m, MCEMU_IN_TXEN, 0, 1);
    uint64_t done = send_packet(m, 2 * MS, '9', 'V', NULL, 0);
    advance(m, 10 * MS);
    CHECK_EQ(nsent, 7); /* @ id cmd len data(2) chk */
    CHECK_EQ(sent[0].start, done + m->p.latency_ns);
}

static void test_dropping_the_enable_mid_reply_holds_the_rest_for_the_next_one(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    mcemu_pin(m, MCEMU_IN_TXEN, 0, 1);
    uint64_t done = send_packet(m, 1 * MS, '9', 'A', NULL, 0);
    uint64_t first = done + m->p.latency_ns;
    /* low in the middle of byte 2: bytes 0-2 went, 3.. wait */
    mcemu_pin(m, MCEMU_IN_TXEN, first + FRAME_NS(2) + 1000, 0);
    mcemu_pin(m, MCEMU_IN_TXEN, 8 * MS, 1);
    advance(m, 7 * MS);
    CHECK_EQ(nsent, 3);
    advance(m, 20 * MS);
    CHECK_EQ(nsent, 13);
    CHECK_EQ(sent[3].start, 8 * MS);
    proto_rx_t rx;
    CHECK_EQ(framed(0, &rx), 1);
    CHECK_EQ(ndrives, 3);
    CHECK_EQ(drives[1].driven, 0);
    CHECK_EQ(drives[2].t, 8 * MS);
}

static void test_a_broadcast_a_is_answered_with_the_own_id(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    uint8_t two = '2';
    send_packet(m, 1 * MS, '9', 'I', &two, 1);
    mcemu_pin(m, MCEMU_IN_TXEN, 3 * MS, 1);
    send_packet(m, 4 * MS, PROTO_BROADCAST_ID, 'A', NULL, 0);
    advance(m, 10 * MS);
    proto_rx_t rx;
    CHECK_EQ(framed(0, &rx), 1);
    CHECK_EQ(rx.id, '2');
    CHECK_EQ(rx.cmd, 'A');
    CHECK_EQ(rx.n, MC_READ_ALL_REPLY_LEN);
}

/* ------------------------------------------------------------------ the wheel */

static void test_the_wheel_ramps_like_dspid_and_the_counts_follow(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    heartbeats(m, 0, 2000 * MS);
    uint8_t w[2];
    proto_put_u16(w, 100);
    send_packet(m, 100000, '9', 'W', w, 2);
    /* the `W` is in at 1.14 ms: the ramp steps from the window at 2 ms on, 1 mm/s per ms */
    advance(m, 51 * MS);
    CHECK_EQ((int)lround(m->speed_mm_s), 50);
    advance(m, 300 * MS);
    CHECK_EQ((int)lround(m->speed_mm_s), 100);
    /* braking: 2.5 mm/s per ms down to 0 */
    proto_put_u16(w, 0);
    send_packet(m, 300 * MS + 100000, '9', 'W', w, 2);
    advance(m, 321 * MS);
    CHECK(fabs(m->speed_mm_s - 50.0) < 1e-9);
    advance(m, 400 * MS);
    CHECK_EQ(m->speed_mm_s, 0.0);
    /* counts: the true travel at the nominal resolution, all of it since the last read */
    double counts = m->travel_mm / m->p.mm_per_count;
    mcemu_pin(m, MCEMU_IN_TXEN, 400 * MS, 1);
    send_packet(m, 401 * MS, '9', 'P', NULL, 0);
    advance(m, 410 * MS);
    proto_rx_t rx;
    CHECK_EQ(framed(0, &rx), 1);
    CHECK_EQ(rx.cmd, 'P');
    CHECK(fabs(reply_i32(&rx, 0) - counts) <= 1.0);
    CHECK_EQ(m->counts, 0); /* reset by the read */
    unsigned at = nsent;
    send_packet(m, 411 * MS, '9', 'P', NULL, 0);
    advance(m, 420 * MS);
    CHECK_EQ(framed(at, &rx), 1);
    CHECK_EQ(reply_i32(&rx, 0), 0);
}

static void test_a_reversal_brakes_to_zero_first_and_h_stops_at_once(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    heartbeats(m, 0, 1000 * MS);
    uint8_t w[2];
    proto_put_u16(w, 10);
    send_packet(m, 1 * MS, '9', 'W', w, 2);
    advance(m, 100 * MS);
    CHECK_EQ(m->speed_mm_s, 10.0);
    proto_put_u16(w, (uint16_t)-10);
    send_packet(m, 100 * MS + 100000, '9', 'W', w, 2);
    advance(m, 102 * MS); /* window 102: 10 - 2.5 */
    CHECK_EQ(m->speed_mm_s, 7.5);
    advance(m, 106 * MS); /* 0 at 105 (the reversal stops there), then -1 mm/s per ms */
    CHECK_EQ(m->speed_mm_s, -1.0);
    advance(m, 200 * MS);
    CHECK_EQ(m->speed_mm_s, -10.0);
    send_packet(m, 200 * MS + 100000, '9', 'H', NULL, 0);
    advance(m, 201 * MS);
    CHECK_EQ(m->speed_mm_s, 0.0);
    CHECK_EQ(m->target_mm_s, 0.0);
    CHECK_EQ(m->window_speed_mm_s, 0.0);
}

static void test_a_lost_heartbeat_stops_the_wheel_and_latches_minus_40(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    heartbeats(m, 0, 100 * MS); /* the last rising edge at 99.5 ms */
    uint8_t w[2];
    proto_put_u16(w, 200);
    send_packet(m, 1 * MS, '9', 'W', w, 2);
    advance(m, 104 * MS);
    CHECK(!m->hb_lost);
    CHECK(m->speed_mm_s > 90.0);
    advance(m, 105 * MS); /* 5.5 ms after the last edge: the window at 105 ms */
    CHECK(m->hb_lost);
    CHECK_EQ(m->speed_mm_s, 0.0);
    CHECK_EQ(m->status, ST_HEARTBEAT_LOST);
    CHECK_EQ(m->hb_missed, 1);
    /* back: recovered, the setpoint stays 0; `e` reads -40 and clears it */
    heartbeats(m, 110 * MS, 200 * MS);
    mcemu_pin(m, MCEMU_IN_TXEN, 110 * MS, 1);
    send_packet(m, 111 * MS, '9', 'e', NULL, 0);
    advance(m, 150 * MS);
    CHECK(!m->hb_lost);
    CHECK_EQ(m->speed_mm_s, 0.0);
    proto_rx_t rx;
    CHECK_EQ(framed(0, &rx), 1);
    CHECK_EQ(proto_get_i16(rx.data), ST_HEARTBEAT_LOST);
    CHECK_EQ(m->status, 0);
}

/* ------------------------------------------------------------------ receive errors */

static void test_receive_errors_are_latched_like_the_firmware(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    heartbeats(m, 0, 100 * MS);
    uint8_t pkt[PROTO_MAX_PACKET];
    uint8_t len = proto_encode(pkt, '9', 'V', NULL, 0);
    pkt[len - 1] ^= 0x55;
    for (uint8_t k = 0; k < len; k++)
        mcemu_byte(m, MS + FRAME_NS(k), MS + FRAME_NS(k + 1), pkt[k], 0);
    advance(m, 3 * MS);
    CHECK_EQ(m->status, ST_CHECKSUM);
    send_packet(m, 4 * MS, '9', 'Q', NULL, 0);
    advance(m, 6 * MS);
    CHECK_EQ(m->status, ST_UNKNOWN_COMMAND);
    uint8_t extra = 1;
    send_packet(m, 7 * MS, '9', 'V', &extra, 1);
    advance(m, 9 * MS);
    CHECK_EQ(m->status, ST_PARSE_INCOMPLETE);
    mcemu_byte(m, 10 * MS, 10 * MS + FRAME_NS(1), '@', 0); /* an unfinished packet */
    advance(m, 20 * MS);
    CHECK_EQ(m->status, ST_TIMEOUT);
    /* a packet for another ID is framed, not answered, and is no error */
    m->status = 0;
    mcemu_pin(m, MCEMU_IN_TXEN, 20 * MS, 1);
    send_packet(m, 21 * MS, '5', 'V', NULL, 0);
    advance(m, 30 * MS);
    CHECK_EQ(m->status, 0);
    CHECK_EQ(nsent, 0);
}

/* ------------------------------------------------------------------ test hooks */

static void test_dropped_replies_are_not_sent_and_the_next_one_is(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    mcemu_pin(m, MCEMU_IN_TXEN, 0, 1);
    CHECK_EQ(mcemu_ctl(m, 0, MCEMU_CTL_DROP, 2, 0.0), 0);
    send_packet(m, 1 * MS, '9', 'V', NULL, 0);
    send_packet(m, 3 * MS, '9', 'V', NULL, 0);
    advance(m, 5 * MS);
    CHECK_EQ(nsent, 0);
    CHECK_EQ(m->replies_dropped, 2);
    CHECK_EQ(m->requests, 0); /* not acted on: an `A` would have left its counts */
    send_packet(m, 6 * MS, '9', 'V', NULL, 0);
    advance(m, 10 * MS);
    CHECK_EQ(nsent, 7);
}

static void test_a_corrupted_reply_fails_the_receivers_checksum_once(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    mcemu_pin(m, MCEMU_IN_TXEN, 0, 1);
    CHECK_EQ(mcemu_ctl(m, 0, MCEMU_CTL_CORRUPT, 1, 0.0), 0);
    send_packet(m, 1 * MS, '9', 'C', NULL, 0);
    advance(m, 4 * MS);
    proto_rx_t rx;
    CHECK_EQ(framed(0, &rx), ST_CHECKSUM);
    unsigned at = nsent;
    send_packet(m, 5 * MS, '9', 'C', NULL, 0);
    advance(m, 9 * MS);
    CHECK_EQ(framed(at, &rx), 1);
    CHECK_EQ(m->replies_corrupted, 1);
}

static void test_a_reply_delay_moves_the_reply_and_nothing_else(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    mcemu_pin(m, MCEMU_IN_TXEN, 0, 1);
    CHECK_EQ(mcemu_ctl(m, 0, MCEMU_CTL_DELAY, 3 * (int64_t)MS, 0.0), 0);
    uint64_t done = send_packet(m, 1 * MS, '9', 'V', NULL, 0);
    advance(m, 10 * MS);
    CHECK_EQ(nsent, 7);
    CHECK_EQ(sent[0].start, done + m->p.latency_ns + 3 * MS);
    CHECK(mcemu_ctl(m, 0, MCEMU_CTL_DELAY, -1, 0.0) != 0);
    CHECK(mcemu_ctl(m, 0, 99, 0, 0.0) != 0);
}

static void test_a_muted_emulator_neither_answers_nor_drives(void)
{
    mcemu_t *m = fresh();
    select_at(m, 0, 1);
    mcemu_pin(m, MCEMU_IN_TXEN, 0, 1);
    advance(m, MS);
    CHECK_EQ(ndrives, 1);
    CHECK_EQ(mcemu_ctl(m, MS, MCEMU_CTL_MUTE, 1, 0.0), 0);
    CHECK_EQ(ndrives, 2);
    CHECK_EQ(drives[1].driven, 0);
    send_packet(m, 2 * MS, '9', 'R', NULL, 0);
    advance(m, 10 * MS);
    CHECK_EQ(nsent, 0);
    CHECK_EQ(mcemu_ctl(m, 10 * MS, MCEMU_CTL_MUTE, 0, 0.0), 0);
    send_packet(m, 11 * MS, '9', 'R', NULL, 0);
    advance(m, 20 * MS);
    proto_rx_t rx;
    CHECK_EQ(framed(0, &rx), 1);
}

static void test_a_speed_scale_moves_the_truth_not_the_counts(void)
{
    double travel[2];
    int64_t counts[2];
    for (int run = 0; run < 2; run++) {
        mcemu_t *m = fresh();
        select_at(m, 0, 1);
        heartbeats(m, 0, 1000 * MS);
        if (run == 1)
            CHECK_EQ(mcemu_ctl(m, 0, MCEMU_CTL_SCALE, 0, 1.1), 0);
        uint8_t w[2];
        proto_put_u16(w, 300);
        send_packet(m, 1 * MS, '9', 'W', w, 2);
        double sum = 0.0;
        for (uint64_t t = 0; t < 900 * MS; t += MS) {
            advance(m, t);
            sum += mcemu_window_travel_mm(m, t);
        }
        CHECK(fabs(sum - m->travel_mm) < 1e-6); /* the kinematics sees every window once */
        travel[run] = m->travel_mm;
        counts[run] = m->counts_total;
    }
    CHECK_EQ(counts[0], counts[1]);
    CHECK(fabs(travel[1] / travel[0] - 1.1) < 1e-12);
    CHECK(mcemu_ctl(&emu, 0, MCEMU_CTL_SCALE, 0, NAN) != 0);
}

void run_mcemu_tests(void)
{
    RUN_TEST(test_commands_wait_for_the_chip_select_and_i_needs_it_high);
    RUN_TEST(test_a_reply_waits_for_the_tx_enable_then_goes_back_to_back);
    RUN_TEST(test_with_the_enable_up_the_reply_starts_a_latency_after_the_request);
    RUN_TEST(test_dropping_the_enable_mid_reply_holds_the_rest_for_the_next_one);
    RUN_TEST(test_a_broadcast_a_is_answered_with_the_own_id);
    RUN_TEST(test_the_wheel_ramps_like_dspid_and_the_counts_follow);
    RUN_TEST(test_a_reversal_brakes_to_zero_first_and_h_stops_at_once);
    RUN_TEST(test_a_lost_heartbeat_stops_the_wheel_and_latches_minus_40);
    RUN_TEST(test_receive_errors_are_latched_like_the_firmware);
    RUN_TEST(test_dropped_replies_are_not_sent_and_the_next_one_is);
    RUN_TEST(test_a_corrupted_reply_fails_the_receivers_checksum_once);
    RUN_TEST(test_a_reply_delay_moves_the_reply_and_nothing_else);
    RUN_TEST(test_a_muted_emulator_neither_answers_nor_drives);
    RUN_TEST(test_a_speed_scale_moves_the_truth_not_the_counts);
}
