/* Layer-4 dispatch: lookup, length check, PROTO_LEN_ANY, handler call. */
#include <stddef.h>
#include <string.h>

#include "proto.h"
#include "test_suites.h"
#include "unit_test.h"

static int calls;
static const proto_rx_t *seen;

static void record(const proto_rx_t *pkt)
{
    calls++;
    seen = pkt;
}

static const proto_command_t table[] = {
    {'W', 2, record},
    {'H', 0, record},
    {'z', PROTO_LEN_ANY, record},
    {'V', 0, NULL},
};
#define TABLE_COUNT ((uint8_t)(sizeof table / sizeof table[0]))

static proto_rx_t pkt;
static uint8_t pkt_data[PROTO_MAX_DATA];

/* A packet as a receiver with cap bytes of storage completes it. */
static void make_packet_kept(uint8_t cmd, uint8_t n, uint8_t cap)
{
    uint8_t i;

    memset(&pkt, 0, sizeof pkt);
    proto_rx_setup(&pkt, pkt_data, cap);
    pkt.id = '1';
    pkt.cmd = cmd;
    pkt.n = n;
    for (i = 0; i < n && i < pkt.cap; i++) {
        pkt.data[i] = (uint8_t)(0xa0u + i);
    }
    calls = 0;
    seen = NULL;
}

static void make_packet(uint8_t cmd, uint8_t n)
{
    make_packet_kept(cmd, n, PROTO_MAX_DATA);
}

static void test_dispatch_runs_handler_with_the_packet(void)
{
    make_packet('W', 2);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_OK);
    CHECK_EQ(calls, 1);
    CHECK(seen == &pkt);
    CHECK_EQ(seen->data[1], 0xa1);
}

static void test_unknown_command_is_minus_7_and_runs_nothing(void)
{
    make_packet('Q', 0);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_UNKNOWN_COMMAND);
    CHECK_EQ(calls, 0);
}

static void test_lowercase_letter_is_a_different_command(void)
{
    make_packet('w', 2);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_UNKNOWN_COMMAND);
}

static void test_wrong_data_length_is_minus_9_and_runs_nothing(void)
{
    make_packet('W', 1);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_PARSE_INCOMPLETE);
    make_packet('W', 3);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_PARSE_INCOMPLETE);
    make_packet('H', 1);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_PARSE_INCOMPLETE);
    CHECK_EQ(calls, 0);
}

static void test_len_any_accepts_every_length(void)
{
    uint8_t n;

    for (n = 0; n <= PROTO_MAX_DATA; n++) {
        make_packet('z', n);
        CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_OK);
        CHECK_EQ(calls, 1);
        CHECK_EQ(seen->n, n);
    }
}

static void test_more_data_than_the_receiver_keeps_is_minus_8_and_runs_nothing(void)
{
    make_packet_kept('z', 4, 4);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_OK);
    CHECK_EQ(calls, 1);
    make_packet_kept('z', 5, 4);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_BUFFER_OVERFLOW);
    make_packet_kept('z', PROTO_MAX_DATA, 0);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_BUFFER_OVERFLOW);
    CHECK_EQ(calls, 0);
    /* a wrong length is -9 first, whatever the storage */
    make_packet_kept('W', 3, 2);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_PARSE_INCOMPLETE);
    make_packet_kept('W', 2, 2);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_OK);
}

static void test_null_handler_validates_only(void)
{
    make_packet('V', 0);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_OK);
    make_packet('V', 2);
    CHECK_EQ(proto_dispatch(table, TABLE_COUNT, &pkt), ST_PARSE_INCOMPLETE);
}

static void test_empty_table_knows_no_command(void)
{
    make_packet('W', 2);
    CHECK_EQ(proto_dispatch(table, 0, &pkt), ST_UNKNOWN_COMMAND);
}

#define MC_ROW(name, letter, req, reply) {(letter), (req), NULL},
static const proto_command_t mc_table[] = {MC_COMMANDS(MC_ROW)};

static void test_catalog_table_accepts_each_mc_request_length_only(void)
{
    uint8_t count = (uint8_t)(sizeof mc_table / sizeof mc_table[0]);
    uint8_t i;

    CHECK_EQ(count, MC_COMMAND_COUNT);
    for (i = 0; i < count; i++) {
        make_packet(mc_table[i].cmd, (uint8_t)mc_table[i].req_len);
        CHECK_EQ(proto_dispatch(mc_table, count, &pkt), ST_OK);
        make_packet(mc_table[i].cmd, (uint8_t)(mc_table[i].req_len + 1));
        CHECK_EQ(proto_dispatch(mc_table, count, &pkt), ST_PARSE_INCOMPLETE);
    }
}

void run_dispatch_tests(void)
{
    RUN_TEST(test_dispatch_runs_handler_with_the_packet);
    RUN_TEST(test_unknown_command_is_minus_7_and_runs_nothing);
    RUN_TEST(test_lowercase_letter_is_a_different_command);
    RUN_TEST(test_wrong_data_length_is_minus_9_and_runs_nothing);
    RUN_TEST(test_len_any_accepts_every_length);
    RUN_TEST(test_more_data_than_the_receiver_keeps_is_minus_8_and_runs_nothing);
    RUN_TEST(test_null_handler_validates_only);
    RUN_TEST(test_empty_table_knows_no_command);
    RUN_TEST(test_catalog_table_accepts_each_mc_request_length_only);
}
