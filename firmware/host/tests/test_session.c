/* Event offsets, tick timing and node mode of the decoder (docs/protocol.md). */
#include <string.h>

#include "../decode_session.h"
#include "../hex_text.h"
#include "../node_tables.h"
#include "capture.h"
#include "decode_suites.h"
#include "tests/unit_test.h"

static decode_session_t s;

static void start(int timed, const char *node, uint8_t id)
{
    const proto_command_t *table = NULL;
    uint8_t count = 0;
    uint8_t keep = PROTO_MAX_DATA;
    event_writer_t *w = capture_start(timed);

    if (node != NULL) {
        node_table(node, &table, &count, &keep);
    }
    decode_session_init(&s, w, table, count, id, keep);
}

static void feed_hex(const char *hex)
{
    uint8_t bytes[256];
    size_t bad = 0;
    long n = hex_decode(hex, strlen(hex), bytes, &bad);

    if (n > 0) {
        decode_bytes(&s, bytes, (size_t)n);
    }
}

#define PKT_W_300 "40315703012cf8" /* '1' W 012c */

static void test_packet_offset_is_its_header_index(void)
{
    start(0, NULL, 0);
    feed_hex("00" PKT_W_300);
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 0, \"code\": -5, \"name\": \"out_of_sequence\"}\n"
              "{\"event\": \"packet\", \"offset\": 1, \"id\": \"1\", \"cmd\": \"W\", "
              "\"data\": \"012c\"}\n");
}

static void test_checksum_error_offset_is_the_checksum_byte(void)
{
    start(0, NULL, 0);
    feed_hex("ff40315703012cf9");
    CHECK(strstr(capture_text(), "\"offset\": 7, \"code\": -1, \"name\": \"checksum\"") != NULL);
}

static void test_buffer_overflow_offset_is_the_cmdlen_byte(void)
{
    start(0, NULL, 0);
    feed_hex("40315741");
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 3, \"code\": -8, \"name\": \"buffer_overflow\"}\n");
}

static void test_each_stray_byte_is_one_event_at_its_offset(void)
{
    start(0, NULL, 0);
    feed_hex("0a0b");
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 0, \"code\": -5, \"name\": \"out_of_sequence\"}\n"
              "{\"event\": \"error\", \"offset\": 1, \"code\": -5, \"name\": \"out_of_sequence\"}\n");
}

static void test_sniffer_reports_packets_for_every_id_and_command(void)
{
    start(0, NULL, 0);
    feed_hex("40375101c9"); /* '7' 'Q': nobody's, unknown everywhere */
    CHECK_STR(capture_text(),
              "{\"event\": \"packet\", \"offset\": 0, \"id\": \"7\", \"cmd\": \"Q\", "
              "\"data\": \"\"}\n");
}

static void test_offsets_continue_across_reads(void)
{
    start(0, NULL, 0);
    feed_hex("0040315703");
    feed_hex("012cf8");
    CHECK(strstr(capture_text(), "{\"event\": \"packet\", \"offset\": 1,") != NULL);
}

static void test_framing_byte_is_dropped_but_counts_for_offsets(void)
{
    start(0, NULL, 0);
    feed_hex("4031");
    decode_framing_byte(&s);
    feed_hex("55");
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 2, \"code\": -3, \"name\": \"framing\"}\n"
              "{\"event\": \"error\", \"offset\": 3, \"code\": -5, \"name\": \"out_of_sequence\"}\n");
}

static void test_overrun_offset_is_bytes_delivered_before_it(void)
{
    start(0, NULL, 0);
    feed_hex("403157");
    decode_fault(&s, ST_OVERRUN);
    decode_fault(&s, ST_RX_QUEUE_OVERFLOW);
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 3, \"code\": -4, \"name\": \"overrun\"}\n"
              "{\"event\": \"error\", \"offset\": 3, \"code\": -11, "
              "\"name\": \"rx_queue_overflow\"}\n");
}

static void test_timeout_is_at_header_offset_and_tick_time(void)
{
    start(1, NULL, 0);
    decode_advance(&s, 1500);
    feed_hex("004031");
    decode_advance(&s, 100000);
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 0, \"t_us\": 1500, \"code\": -5, "
              "\"name\": \"out_of_sequence\"}\n"
              "{\"event\": \"error\", \"offset\": 1, \"t_us\": 6000, \"code\": -2, "
              "\"name\": \"timeout\"}\n");
}

static void test_tick_at_the_input_time_comes_before_its_bytes(void)
{
    start(1, NULL, 0);
    feed_hex("403157"); /* at t = 0 */
    decode_advance(&s, 5000);
    feed_hex("03");
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 0, \"t_us\": 5000, \"code\": -2, "
              "\"name\": \"timeout\"}\n"
              "{\"event\": \"error\", \"offset\": 3, \"t_us\": 5000, \"code\": -5, "
              "\"name\": \"out_of_sequence\"}\n");
}

static void test_byte_just_before_the_fifth_tick_keeps_the_packet(void)
{
    start(1, NULL, 0);
    feed_hex("403157");
    decode_advance(&s, 4999);
    feed_hex("03012cf8");
    decode_advance(&s, 8999);
    CHECK_STR(capture_text(),
              "{\"event\": \"packet\", \"offset\": 0, \"t_us\": 4999, \"id\": \"1\", "
              "\"cmd\": \"W\", \"data\": \"012c\"}\n");
}

static void test_timeout_takes_4_to_5_ms_depending_on_phase(void)
{
    start(1, NULL, 0);
    decode_advance(&s, 999);
    feed_hex("40");
    decode_advance(&s, 5000); /* 4.001 ms of silence: the 5th tick */
    decode_advance(&s, 6000);
    feed_hex("40");           /* at a tick instant: that tick precedes the byte */
    decode_advance(&s, 10999);
    CHECK_EQ(capture_len(), strlen(capture_text()));
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 0, \"t_us\": 5000, \"code\": -2, "
              "\"name\": \"timeout\"}\n");
    decode_advance(&s, 11000);
    CHECK(strstr(capture_text(), "\"offset\": 1, \"t_us\": 11000, \"code\": -2") != NULL);
}

static void test_without_time_advancing_no_timeout_happens(void)
{
    start(1, NULL, 0);
    feed_hex("403157");
    CHECK_STR(capture_text(), "");
    CHECK_EQ(proto_rx_open(&s.rx), 1);
}

static void test_long_idle_gap_applies_no_events(void)
{
    start(1, NULL, 0);
    decode_advance(&s, DECODE_MAX_T_US);
    CHECK_EQ(s.ticks_done, DECODE_MAX_T_US / PROTO_TICK_US);
    feed_hex("40");
    decode_advance(&s, DECODE_MAX_T_US + 5000);
    CHECK(strstr(capture_text(), "\"t_us\": 1000000000000005000, \"code\": -2") != NULL);
}

static void test_node_prints_own_and_broadcast_packets(void)
{
    start(0, "mc", '1');
    feed_hex(PKT_W_300);
    feed_hex("40304801b9"); /* '0' H: broadcast halt */
    CHECK_STR(capture_text(),
              "{\"event\": \"packet\", \"offset\": 0, \"id\": \"1\", \"cmd\": \"W\", "
              "\"data\": \"012c\"}\n"
              "{\"event\": \"packet\", \"offset\": 7, \"id\": \"0\", \"cmd\": \"H\", "
              "\"data\": \"\"}\n");
}

static void test_node_is_silent_about_other_ids_good_packets(void)
{
    start(0, "mc", '2');
    feed_hex(PKT_W_300);
    feed_hex("40315101c3"); /* '1' Q: unknown, but not ours */
    CHECK_STR(capture_text(), "");
}

static void test_node_still_reports_bad_checksum_of_other_ids(void)
{
    start(0, "mc", '2');
    feed_hex("40315703012cf7");
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 6, \"code\": -1, \"name\": \"checksum\"}\n");
}

static void test_node_unknown_command_is_minus_7_at_header(void)
{
    start(0, "mc", '1');
    feed_hex("0040315101c3");
    CHECK(strstr(capture_text(),
                 "{\"event\": \"error\", \"offset\": 1, \"code\": -7, "
                 "\"name\": \"unknown_command\"}\n") != NULL);
}

static void test_node_wrong_length_is_minus_9_at_header(void)
{
    start(1, "mc", '1');
    decode_advance(&s, 20);
    feed_hex("4031570201cb"); /* W with one data byte */
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 0, \"t_us\": 20, \"code\": -9, "
              "\"name\": \"parse_incomplete\"}\n");
}

static void test_supervisor_node_accepts_echo_of_any_length(void)
{
    start(0, "supervisor", '1');
    feed_hex("40317a01ec");
    feed_hex("40317a0461626315");
    CHECK(strstr(capture_text(), "\"cmd\": \"z\", \"data\": \"\"}\n") != NULL);
    CHECK(strstr(capture_text(), "\"cmd\": \"z\", \"data\": \"616263\"}\n") != NULL);
}

static void test_supervisor_and_mc_tables_differ(void)
{
    start(0, "mc", '1');
    feed_hex("40317a01ec");
    CHECK(strstr(capture_text(), "\"code\": -7") != NULL);
}

static void test_unknown_node_kind_has_no_table(void)
{
    const proto_command_t *table = NULL;
    uint8_t count = 0;

    CHECK_EQ(node_table("dspid", &table, &count, NULL), 0);
    CHECK_EQ(node_table("mc", &table, &count, NULL), 1);
    CHECK_EQ(count, MC_COMMAND_COUNT);
    CHECK_EQ(node_table("supervisor", &table, &count, NULL), 1);
    CHECK_EQ(count, SUPERVISOR_COMMAND_COUNT);
}

void run_session_tests(void)
{
    RUN_TEST(test_packet_offset_is_its_header_index);
    RUN_TEST(test_checksum_error_offset_is_the_checksum_byte);
    RUN_TEST(test_buffer_overflow_offset_is_the_cmdlen_byte);
    RUN_TEST(test_each_stray_byte_is_one_event_at_its_offset);
    RUN_TEST(test_sniffer_reports_packets_for_every_id_and_command);
    RUN_TEST(test_offsets_continue_across_reads);
    RUN_TEST(test_framing_byte_is_dropped_but_counts_for_offsets);
    RUN_TEST(test_overrun_offset_is_bytes_delivered_before_it);
    RUN_TEST(test_timeout_is_at_header_offset_and_tick_time);
    RUN_TEST(test_tick_at_the_input_time_comes_before_its_bytes);
    RUN_TEST(test_byte_just_before_the_fifth_tick_keeps_the_packet);
    RUN_TEST(test_timeout_takes_4_to_5_ms_depending_on_phase);
    RUN_TEST(test_without_time_advancing_no_timeout_happens);
    RUN_TEST(test_long_idle_gap_applies_no_events);
    RUN_TEST(test_node_prints_own_and_broadcast_packets);
    RUN_TEST(test_node_is_silent_about_other_ids_good_packets);
    RUN_TEST(test_node_still_reports_bad_checksum_of_other_ids);
    RUN_TEST(test_node_unknown_command_is_minus_7_at_header);
    RUN_TEST(test_node_wrong_length_is_minus_9_at_header);
    RUN_TEST(test_supervisor_node_accepts_echo_of_any_length);
    RUN_TEST(test_supervisor_and_mc_tables_differ);
    RUN_TEST(test_unknown_node_kind_has_no_table);
}
