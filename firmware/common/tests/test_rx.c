/* Layer-3 receive state machine: every transition of docs/protocol.md. */
#include <string.h>

#include "proto.h"
#include "test_suites.h"
#include "unit_test.h"

/* Returned by feed() when a byte before the last one already produced a result. */
#define EARLY_RESULT 99

static proto_rx_t rx;
static uint8_t rx_data[PROTO_MAX_DATA];

/* Feed n bytes; every byte but the last must give PROTO_RX_NONE. Returns the last result. */
static int8_t feed(const uint8_t *b, size_t n)
{
    size_t i;

    for (i = 0; i + 1 < n; i++) {
        if (proto_rx_byte(&rx, b[i]) != PROTO_RX_NONE) {
            return EARLY_RESULT;
        }
    }
    return proto_rx_byte(&rx, b[n - 1]);
}

/* Open a packet and take it to the given state with a CmdLen of 3 ('W' with 2 bytes). */
static void open_to(uint8_t state)
{
    static const uint8_t head[] = {'@', '1', 'W', 0x03, 0x01, 0x2c};
    uint8_t i;

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    for (i = 0; rx.state != state; i++) {
        proto_rx_byte(&rx, head[i]);
    }
}

static void test_idle_byte_other_than_header_is_out_of_sequence(void)
{
    unsigned b;

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    for (b = 0; b < 256; b++) {
        if (b == '@') {
            continue;
        }
        CHECK_EQ(proto_rx_byte(&rx, (uint8_t)b), ST_OUT_OF_SEQUENCE);
        CHECK_EQ(rx.state, PROTO_RX_IDLE);
    }
}

static void test_header_opens_a_packet(void)
{
    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(proto_rx_open(&rx), 0);
    CHECK_EQ(proto_rx_byte(&rx, '@'), PROTO_RX_NONE);
    CHECK_EQ(rx.state, PROTO_RX_ID);
    CHECK_EQ(proto_rx_open(&rx), 1);
}

static void test_id_and_cmd_accept_any_byte_even_header(void)
{
    static const uint8_t pkt[] = {'@', '@', '@', 0x01, 0xc1};
    static const uint8_t high[] = {'@', 0xff, 0x00, 0x01, 0x40};

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(pkt, sizeof pkt), PROTO_RX_PACKET);
    CHECK_EQ(rx.id, '@');
    CHECK_EQ(rx.cmd, '@');
    CHECK_EQ(feed(high, sizeof high), PROTO_RX_PACKET);
    CHECK_EQ(rx.id, 0xff);
    CHECK_EQ(rx.cmd, 0x00);
}

static void test_cmdlen_0_is_buffer_overflow_and_idle(void)
{
    static const uint8_t pkt[] = {'@', '1', 'W', 0x00};

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(pkt, sizeof pkt), ST_BUFFER_OVERFLOW);
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
}

static void test_cmdlen_65_and_above_is_buffer_overflow(void)
{
    static const uint8_t len65[] = {'@', '1', 'z', PROTO_MAX_RX_BUFF + 1};
    static const uint8_t len255[] = {'@', '1', 'z', 0xff};

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(len65, sizeof len65), ST_BUFFER_OVERFLOW);
    CHECK_EQ(feed(len255, sizeof len255), ST_BUFFER_OVERFLOW);
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
}

static void test_cmdlen_1_goes_straight_to_checksum(void)
{
    static const uint8_t head[] = {'@', '1', 'A', 0x01};

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(head, sizeof head), PROTO_RX_NONE);
    CHECK_EQ(rx.state, PROTO_RX_CHECKSUM);
    CHECK_EQ(proto_rx_byte(&rx, 0x40 + 0x31 + 0x41 + 0x01), PROTO_RX_PACKET);
    CHECK_EQ(rx.n, 0);
}

static void test_cmdlen_2_carries_one_data_byte(void)
{
    static const uint8_t pkt[] = {'@', '1', 'I', 0x02, '5', 0x40 + 0x31 + 0x49 + 0x02 + 0x35};

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(pkt, 4), PROTO_RX_NONE);
    CHECK_EQ(rx.state, PROTO_RX_DATA);
    CHECK_EQ(feed(pkt + 4, 2), PROTO_RX_PACKET);
    CHECK_EQ(rx.n, 1);
    CHECK_EQ(rx.data[0], '5');
}

static void test_cmdlen_64_carries_63_data_bytes(void)
{
    uint8_t data[PROTO_MAX_DATA];
    uint8_t pkt[PROTO_MAX_PACKET];
    uint8_t i;
    uint8_t n;

    for (i = 0; i < sizeof data; i++) {
        data[i] = (uint8_t)(i * 7u + 3u);
    }
    n = proto_encode(pkt, '2', 'z', data, sizeof data);
    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(pkt, (size_t)(n - 1)), PROTO_RX_NONE);
    CHECK_EQ(rx.state, PROTO_RX_CHECKSUM);
    CHECK_EQ(proto_rx_byte(&rx, pkt[n - 1]), PROTO_RX_PACKET);
    CHECK_EQ(rx.len, PROTO_MAX_RX_BUFF);
    CHECK_MEM(rx.data, rx.n, data, sizeof data);
}

static void test_a_packet_longer_than_the_storage_is_framed_whole_and_keeps_its_head(void)
{
    static const uint8_t data[] = {1, 2, 3, 4, 5, 6, 7};
    uint8_t small[3] = {0, 0, 0};
    uint8_t pkt[PROTO_MAX_PACKET];
    uint8_t n = proto_encode(pkt, '1', 'z', data, sizeof data);

    proto_rx_setup(&rx, small, 2);
    CHECK_EQ(rx.cap, 2);
    CHECK_EQ(feed(pkt, n), PROTO_RX_PACKET); /* the checksum covers every byte */
    CHECK_EQ(rx.n, sizeof data);
    CHECK_EQ(proto_rx_whole(&rx), 0);
    CHECK_EQ(small[0], 1);
    CHECK_EQ(small[1], 2);
    CHECK_EQ(small[2], 0); /* nothing written past the storage */
    pkt[6] ^= 0x10;        /* a byte it does not keep still fails the checksum */
    CHECK_EQ(feed(pkt, n), ST_CHECKSUM);
    n = proto_encode(pkt, '1', 'W', data, 2);
    CHECK_EQ(feed(pkt, n), PROTO_RX_PACKET);
    CHECK_EQ(proto_rx_whole(&rx), 1);
    proto_rx_setup(&rx, small, 200);
    CHECK_EQ(rx.cap, PROTO_MAX_DATA);
}

static void test_completed_packet_describes_id_cmd_and_data(void)
{
    static const uint8_t data[] = {0xfe, 0xd4};
    uint8_t pkt[PROTO_MAX_PACKET];
    uint8_t n = proto_encode(pkt, '2', 'W', data, sizeof data);

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(pkt, n), PROTO_RX_PACKET);
    CHECK_EQ(rx.id, '2');
    CHECK_EQ(rx.cmd, 'W');
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
    CHECK_MEM(rx.data, rx.n, data, sizeof data);
}

static void test_bad_checksum_is_minus_1_and_idle(void)
{
    uint8_t pkt[PROTO_MAX_PACKET];
    uint8_t n = proto_encode(pkt, '1', 'H', NULL, 0);

    pkt[n - 1] ^= 0x01;
    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(pkt, n), ST_CHECKSUM);
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
}

static void test_corrupt_data_byte_fails_the_checksum(void)
{
    static const uint8_t data[] = {0x01, 0x2c};
    uint8_t pkt[PROTO_MAX_PACKET];
    uint8_t n = proto_encode(pkt, '1', 'W', data, sizeof data);

    pkt[5] = 0x2d;
    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(pkt, n), ST_CHECKSUM);
}

static void test_header_inside_bad_packet_is_not_reexamined(void)
{
    /* The data holds a complete valid packet; the outer packet's checksum is wrong. The
     * receiver must not back up into it after the error. */
    uint8_t inner[PROTO_MAX_PACKET];
    uint8_t outer[PROTO_MAX_PACKET];
    uint8_t ni = proto_encode(inner, '1', 'H', NULL, 0);
    uint8_t no = proto_encode(outer, '1', 'z', inner, ni);

    outer[no - 1] ^= 0xff;
    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(outer, no), ST_CHECKSUM);
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
    CHECK_EQ(proto_rx_byte(&rx, 'x'), ST_OUT_OF_SEQUENCE);
}

static void test_header_as_bad_checksum_byte_is_consumed(void)
{
    static const uint8_t pkt[] = {'@', '1', 'H', 0x01, '@'};

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(pkt, sizeof pkt), ST_CHECKSUM);
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
    /* Had the '@' opened a packet, this would be its ID and give no event. */
    CHECK_EQ(proto_rx_byte(&rx, '1'), ST_OUT_OF_SEQUENCE);
}

static void test_header_as_bad_cmdlen_is_consumed(void)
{
    static const uint8_t pkt[] = {'@', '1', 'W', 0xc0};

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(pkt, sizeof pkt), ST_BUFFER_OVERFLOW);
    CHECK_EQ(proto_rx_byte(&rx, '@'), PROTO_RX_NONE);
    CHECK_EQ(rx.state, PROTO_RX_ID);
}

static void test_back_to_back_packets_are_each_reported(void)
{
    uint8_t stream[2 * PROTO_MAX_PACKET];
    uint8_t n1 = proto_encode(stream, '1', 'V', NULL, 0);
    uint8_t n2 = proto_encode(stream + n1, '2', 'C', NULL, 0);

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(feed(stream, n1), PROTO_RX_PACKET);
    CHECK_EQ(rx.id, '1');
    CHECK_EQ(feed(stream + n1, n2), PROTO_RX_PACKET);
    CHECK_EQ(rx.id, '2');
}

static void test_for_node_accepts_own_id_and_broadcast_only(void)
{
    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    rx.id = '1';
    CHECK_EQ(proto_rx_for_node(&rx, '1'), 1);
    CHECK_EQ(proto_rx_for_node(&rx, '2'), 0);
    rx.id = PROTO_BROADCAST_ID;
    CHECK_EQ(proto_rx_for_node(&rx, '1'), 1);
    CHECK_EQ(proto_rx_for_node(&rx, '9'), 1);
    rx.id = '9';
    CHECK_EQ(proto_rx_for_node(&rx, '1'), 0);
}

static void test_timeout_after_exactly_rx_timeout_ticks_not_before(void)
{
    int i;

    open_to(PROTO_RX_CMD);
    for (i = 1; i < PROTO_RX_TIMEOUT_TICKS; i++) {
        CHECK_EQ(proto_rx_tick(&rx), PROTO_RX_NONE);
        CHECK_EQ(proto_rx_open(&rx), 1);
    }
    CHECK_EQ(proto_rx_tick(&rx), ST_TIMEOUT);
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
}

static void test_timeout_aborts_packet_in_every_open_state(void)
{
    static const uint8_t states[] = {PROTO_RX_ID, PROTO_RX_CMD, PROTO_RX_LEN, PROTO_RX_DATA,
                                     PROTO_RX_CHECKSUM};
    unsigned s;
    int i;

    for (s = 0; s < sizeof states; s++) {
        open_to(states[s]);
        for (i = 1; i < PROTO_RX_TIMEOUT_TICKS; i++) {
            CHECK_EQ(proto_rx_tick(&rx), PROTO_RX_NONE);
        }
        CHECK_EQ(proto_rx_tick(&rx), ST_TIMEOUT);
        CHECK_EQ(rx.state, PROTO_RX_IDLE);
    }
}

static void test_every_byte_of_open_packet_restarts_timeout(void)
{
    static const uint8_t pkt[] = {'@', '1', 'W', 0x03, 0x01, 0x2c, 0xf8};
    unsigned i;
    int t;

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    for (i = 0; i + 1 < sizeof pkt; i++) {
        CHECK_EQ(proto_rx_byte(&rx, pkt[i]), PROTO_RX_NONE);
        for (t = 1; t < PROTO_RX_TIMEOUT_TICKS; t++) {
            CHECK_EQ(proto_rx_tick(&rx), PROTO_RX_NONE);
        }
    }
    CHECK_EQ(proto_rx_byte(&rx, pkt[i]), PROTO_RX_PACKET);
}

static void test_ticks_in_idle_do_nothing(void)
{
    int i;

    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    for (i = 0; i < 3 * PROTO_RX_TIMEOUT_TICKS; i++) {
        CHECK_EQ(proto_rx_tick(&rx), PROTO_RX_NONE);
    }
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
    /* Idle ticks must not pre-load the next packet's timeout. */
    CHECK_EQ(proto_rx_byte(&rx, '@'), PROTO_RX_NONE);
    for (i = 1; i < PROTO_RX_TIMEOUT_TICKS; i++) {
        CHECK_EQ(proto_rx_tick(&rx), PROTO_RX_NONE);
    }
    CHECK_EQ(proto_rx_tick(&rx), ST_TIMEOUT);
}

static void test_byte_after_timeout_is_examined_afresh(void)
{
    int i;

    open_to(PROTO_RX_DATA);
    for (i = 0; i < PROTO_RX_TIMEOUT_TICKS; i++) {
        proto_rx_tick(&rx);
    }
    CHECK_EQ(proto_rx_byte(&rx, 0x2c), ST_OUT_OF_SEQUENCE);
    CHECK_EQ(proto_rx_byte(&rx, '@'), PROTO_RX_NONE);
    CHECK_EQ(rx.state, PROTO_RX_ID);
}

static void test_each_line_fault_aborts_an_open_packet(void)
{
    static const int8_t faults[] = {ST_FRAMING, ST_OVERRUN, ST_RX_QUEUE_OVERFLOW};
    unsigned f;

    for (f = 0; f < sizeof faults; f++) {
        open_to(PROTO_RX_DATA);
        CHECK_EQ(proto_rx_fault(&rx, faults[f]), faults[f]);
        CHECK_EQ(rx.state, PROTO_RX_IDLE);
        CHECK_EQ(proto_rx_byte(&rx, 0x2c), ST_OUT_OF_SEQUENCE);
    }
}

static void test_line_fault_while_idle_is_still_reported(void)
{
    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    CHECK_EQ(proto_rx_fault(&rx, ST_OVERRUN), ST_OVERRUN);
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
}

static void test_corrupted_state_value_recovers_as_idle(void)
{
    proto_rx_setup(&rx, rx_data, sizeof rx_data);
    rx.state = 0x77;
    CHECK_EQ(proto_rx_byte(&rx, 'x'), ST_OUT_OF_SEQUENCE);
    CHECK_EQ(rx.state, PROTO_RX_IDLE);
}

void run_rx_tests(void)
{
    RUN_TEST(test_idle_byte_other_than_header_is_out_of_sequence);
    RUN_TEST(test_header_opens_a_packet);
    RUN_TEST(test_id_and_cmd_accept_any_byte_even_header);
    RUN_TEST(test_cmdlen_0_is_buffer_overflow_and_idle);
    RUN_TEST(test_cmdlen_65_and_above_is_buffer_overflow);
    RUN_TEST(test_cmdlen_1_goes_straight_to_checksum);
    RUN_TEST(test_cmdlen_2_carries_one_data_byte);
    RUN_TEST(test_cmdlen_64_carries_63_data_bytes);
    RUN_TEST(test_completed_packet_describes_id_cmd_and_data);
    RUN_TEST(test_bad_checksum_is_minus_1_and_idle);
    RUN_TEST(test_corrupt_data_byte_fails_the_checksum);
    RUN_TEST(test_header_inside_bad_packet_is_not_reexamined);
    RUN_TEST(test_header_as_bad_checksum_byte_is_consumed);
    RUN_TEST(test_header_as_bad_cmdlen_is_consumed);
    RUN_TEST(test_back_to_back_packets_are_each_reported);
    RUN_TEST(test_for_node_accepts_own_id_and_broadcast_only);
    RUN_TEST(test_timeout_after_exactly_rx_timeout_ticks_not_before);
    RUN_TEST(test_timeout_aborts_packet_in_every_open_state);
    RUN_TEST(test_every_byte_of_open_packet_restarts_timeout);
    RUN_TEST(test_ticks_in_idle_do_nothing);
    RUN_TEST(test_byte_after_timeout_is_examined_afresh);
    RUN_TEST(test_a_packet_longer_than_the_storage_is_framed_whole_and_keeps_its_head);
    RUN_TEST(test_each_line_fault_aborts_an_open_packet);
    RUN_TEST(test_line_fault_while_idle_is_still_reported);
    RUN_TEST(test_corrupted_state_value_recovers_as_idle);
}
