/* A node's port: the ISR half (bytes, faults, ticks) and proto_port_poll together. */
#include <string.h>

#include "proto.h"
#include "test_suites.h"
#include "unit_test.h"

#define MY_ID '1'
#define QUEUE_SIZE 128u
#define CAPACITY ((int)QUEUE_SIZE - 1)

static int calls;
static uint8_t seen_cmd;
static uint8_t seen_id;
static uint8_t seen_n;
static uint8_t seen_data[PROTO_MAX_DATA];
static int16_t status_when_called;

static proto_status_t status;
static proto_port_t port;
static proto_port_config_t config;
static volatile uint16_t queue[QUEUE_SIZE];
static uint8_t port_data[PROTO_MAX_DATA];

static void record(const proto_rx_t *pkt)
{
    calls++;
    seen_cmd = pkt->cmd;
    seen_id = pkt->id;
    seen_n = pkt->n;
    memcpy(seen_data, pkt->data, pkt->n);
    status_when_called = status.code;
}

/* 'E': like record, and the first time the RX ISR queues another 'E' meanwhile (bytes keep
 * arriving while the main loop drains the queue). */
static int16_t status_second_call;
static void isr_packet(uint8_t id, uint8_t cmd, const uint8_t *data, uint8_t n);
static void record_and_receive(const proto_rx_t *pkt)
{
    record(pkt);
    if (calls == 1)
        isr_packet(MY_ID, 'E', NULL, 0);
    else
        status_second_call = status.code;
}

static const proto_command_t table[] = {
    {'W', 2, record},
    {'H', 0, record},
    {'e', 0, record},
    {'E', 0, record_and_receive},
};

static void setup(int16_t status_offset)
{
    calls = 0;
    seen_cmd = 0;
    seen_id = 0;
    seen_n = 0;
    status_when_called = 1;
    status.code = 0;
    config.table = table;
    config.count = (uint8_t)(sizeof table / sizeof table[0]);
    config.status_offset = status_offset;
    config.status = &status;
    proto_port_init(&port, MY_ID, &config, queue, QUEUE_SIZE, port_data, sizeof port_data);
}

static void isr_bytes(const uint8_t *b, size_t n)
{
    size_t i;

    for (i = 0; i < n; i++) {
        proto_port_isr_byte(&port, b[i]);
    }
}

static void isr_strays(int n)
{
    int i;

    for (i = 0; i < n; i++) {
        proto_port_isr_byte(&port, 'x');
    }
}

static void isr_packet(uint8_t id, uint8_t cmd, const uint8_t *data, uint8_t n)
{
    uint8_t pkt[PROTO_MAX_PACKET];

    isr_bytes(pkt, proto_encode(pkt, id, cmd, data, n));
}

static void isr_ticks(int n)
{
    int i;

    for (i = 0; i < n; i++) {
        proto_port_isr_tick(&port);
    }
}

static const uint8_t speed_300[] = {0x01, 0x2c};

static void test_queued_packet_reaches_handler_only_at_poll(void)
{
    setup(0);
    isr_packet(MY_ID, 'W', speed_300, sizeof speed_300);
    CHECK_EQ(calls, 0);
    proto_port_poll(&port);
    CHECK_EQ(calls, 1);
    CHECK_EQ(seen_id, MY_ID);
    CHECK_EQ(seen_cmd, 'W');
    CHECK_MEM(seen_data, seen_n, speed_300, sizeof speed_300);
    CHECK_EQ(proto_status_take(&status), ST_OK);
}

static void test_broadcast_packet_reaches_handler(void)
{
    setup(0);
    isr_packet(PROTO_BROADCAST_ID, 'H', NULL, 0);
    proto_port_poll(&port);
    CHECK_EQ(calls, 1);
    CHECK_EQ(seen_cmd, 'H');
}

static void test_packet_for_other_id_is_dropped_without_error(void)
{
    setup(0);
    isr_packet('2', 'W', speed_300, sizeof speed_300);
    isr_packet('2', 'Q', NULL, 0); /* unknown here, but not ours to judge */
    proto_port_poll(&port);
    CHECK_EQ(calls, 0);
    CHECK_EQ(proto_status_take(&status), ST_OK);
}

static void test_bad_checksum_for_other_id_is_latched(void)
{
    static const uint8_t bad[] = {'@', '2', 'H', 0x01, 0x00};

    setup(0);
    isr_bytes(bad, sizeof bad);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_CHECKSUM);
}

static void test_dispatch_errors_are_latched(void)
{
    setup(0);
    isr_packet(MY_ID, 'Q', NULL, 0);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_UNKNOWN_COMMAND);
    isr_packet(MY_ID, 'W', speed_300, 1);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_PARSE_INCOMPLETE);
    CHECK_EQ(calls, 0);
}

static void test_a_packet_longer_than_the_port_keeps_is_minus_8_plus_offset(void)
{
    static volatile uint16_t q16[16];
    static uint8_t d2[2];
    static const proto_command_t echo[] = {{'z', PROTO_LEN_ANY, record}, {'W', 2, record}};
    static const uint8_t three[] = {1, 2, 3};

    calls = 0;
    status.code = 0;
    static const proto_port_config_t echo_config = {echo, 2, -100, &status};

    proto_port_init(&port, MY_ID, &echo_config, q16, 16, d2, sizeof d2);
    isr_packet(MY_ID, 'z', three, 2);
    proto_port_poll(&port);
    CHECK_EQ(calls, 1);
    isr_packet(MY_ID, 'z', three, 3);
    proto_port_poll(&port);
    CHECK_EQ(calls, 1);
    CHECK_EQ(proto_status_take(&status), ST_BUFFER_OVERFLOW - 100);
    isr_packet(MY_ID, 'W', speed_300, 2);
    proto_port_poll(&port);
    CHECK_EQ(calls, 2);
    CHECK_EQ(proto_status_take(&status), ST_OK);
}

static void test_full_queue_reports_minus_11_after_the_queued_entries(void)
{
    setup(0);
    isr_packet(MY_ID, 'H', NULL, 0);
    isr_strays(CAPACITY - 5);
    proto_port_isr_byte(&port, 'y'); /* no room: lost */
    CHECK_EQ(port.q.lost, 1);
    proto_port_poll(&port);
    CHECK_EQ(calls, 1);
    CHECK_EQ(status_when_called, ST_OK); /* the packet came before the loss */
    /* -11 is the most recent error, so it came after the strays' -5. */
    CHECK_EQ(proto_status_take(&status), ST_RX_QUEUE_OVERFLOW);
}

static void test_overflow_is_reported_before_what_arrived_after_the_loss(void)
{
    setup(0);
    status_second_call = 1;
    isr_packet(MY_ID, 'E', NULL, 0);
    isr_strays(CAPACITY - 4);
    proto_port_isr_byte(&port, 'y'); /* no room: lost */
    proto_port_poll(&port);
    CHECK_EQ(calls, 2);
    /* the second 'E' came after the loss: -11 is latched before it runs, after the -5s */
    CHECK_EQ(status_second_call, ST_RX_QUEUE_OVERFLOW);
    CHECK_EQ(proto_status_take(&status), ST_RX_QUEUE_OVERFLOW);
}

static void test_queue_overflow_is_reported_once(void)
{
    setup(0);
    isr_strays(CAPACITY + 3);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_RX_QUEUE_OVERFLOW);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_OK);
}

static void test_queue_overflow_aborts_the_packet_open_at_the_loss(void)
{
    static const uint8_t head[] = {'@', MY_ID, 'W', 0x03};
    static const uint8_t rest[] = {0x2c, 0xf8};

    setup(0);
    isr_strays(CAPACITY - (int)sizeof head);
    isr_bytes(head, sizeof head);
    proto_port_isr_byte(&port, 0x01); /* lost */
    proto_port_poll(&port);
    CHECK_EQ(proto_rx_open(&port.rx), 0);
    CHECK_EQ(proto_status_take(&status), ST_RX_QUEUE_OVERFLOW);
    isr_bytes(rest, sizeof rest);
    proto_port_poll(&port);
    CHECK_EQ(calls, 0);
    CHECK_EQ(proto_status_take(&status), ST_OUT_OF_SEQUENCE);
}

static void test_fault_marker_on_full_queue_is_a_loss(void)
{
    setup(0);
    isr_strays(CAPACITY);
    proto_port_isr_fault(&port, ST_FRAMING);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_RX_QUEUE_OVERFLOW);
}

static void test_fault_markers_are_processed_in_order_with_bytes(void)
{
    static const uint8_t head[] = {'@', MY_ID};

    setup(0);
    isr_bytes(head, sizeof head);
    proto_port_isr_fault(&port, ST_FRAMING);
    proto_port_isr_byte(&port, 'e');
    proto_port_poll(&port);
    /* In order: the fault aborts "@1", then 'e' is a stray (-5). Out of order, the fault
     * would come first and "@1e" would leave a packet open with -3 latched. */
    CHECK_EQ(proto_status_take(&status), ST_OUT_OF_SEQUENCE);
    CHECK_EQ(proto_rx_open(&port.rx), 0);
}

static void test_fault_marker_aborts_a_packet_in_the_queue(void)
{
    uint8_t pkt[PROTO_MAX_PACKET];
    uint8_t n = proto_encode(pkt, MY_ID, 'W', speed_300, sizeof speed_300);

    setup(0);
    isr_bytes(pkt, 4);
    proto_port_isr_fault(&port, ST_OVERRUN);
    isr_bytes(pkt + 4, (size_t)(n - 4));
    proto_port_poll(&port);
    CHECK_EQ(calls, 0);
    CHECK_EQ(proto_status_take(&status), ST_OUT_OF_SEQUENCE);
}

static void test_last_fault_marker_is_the_latched_status(void)
{
    setup(0);
    proto_port_isr_fault(&port, ST_FRAMING);
    proto_port_isr_fault(&port, ST_OVERRUN);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_OVERRUN);
}

static void test_ticks_are_applied_after_draining_the_queue(void)
{
    static const uint8_t head[] = {'@', MY_ID, 'W'};
    static const uint8_t rest[] = {0x03, 0x01, 0x2c, 0xf8};

    setup(0);
    isr_bytes(head, sizeof head);
    proto_port_poll(&port);
    /* The rest of the packet and enough ticks for a timeout arrive before the next poll:
     * bytes first completes the packet; ticks first would time it out. */
    isr_ticks(PROTO_RX_TIMEOUT_TICKS);
    isr_bytes(rest, sizeof rest);
    proto_port_poll(&port);
    CHECK_EQ(calls, 1);
    CHECK_EQ(proto_status_take(&status), ST_OK);
}

static void test_pending_ticks_time_out_an_open_packet(void)
{
    static const uint8_t head[] = {'@', MY_ID, 'W'};

    setup(0);
    isr_bytes(head, sizeof head);
    isr_ticks(PROTO_RX_TIMEOUT_TICKS - 1);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_OK);
    CHECK_EQ(proto_rx_open(&port.rx), 1);
    isr_ticks(1);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_TIMEOUT);
    CHECK_EQ(proto_rx_open(&port.rx), 0);
}

static void test_tick_count_survives_counter_wrap(void)
{
    static const uint8_t head[] = {'@', MY_ID};

    setup(0);
    port.ticks_counted = 253;
    port.ticks_applied = 253;
    isr_bytes(head, sizeof head);
    isr_ticks(PROTO_RX_TIMEOUT_TICKS); /* 253 -> 2 */
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_TIMEOUT);
}

static void test_status_offset_applies_to_every_latched_error(void)
{
    static const uint8_t bad[] = {'@', MY_ID, 'H', 0x01, 0x00};
    const int16_t off = PROTO_SUPERVISOR_UART2_OFFSET;

    setup(off);
    isr_bytes(bad, sizeof bad);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_CHECKSUM + off);
    isr_packet(MY_ID, 'Q', NULL, 0);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_UNKNOWN_COMMAND + off);
    proto_port_isr_byte(&port, '@');
    isr_ticks(PROTO_RX_TIMEOUT_TICKS);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_TIMEOUT + off);
    isr_strays(CAPACITY + 1);
    proto_port_poll(&port);
    CHECK_EQ(proto_status_take(&status), ST_RX_QUEUE_OVERFLOW + off);
}

static void test_good_packet_with_offset_latches_nothing(void)
{
    setup(PROTO_SUPERVISOR_UART2_OFFSET);
    isr_packet(MY_ID, 'e', NULL, 0);
    proto_port_poll(&port);
    CHECK_EQ(calls, 1);
    CHECK_EQ(proto_status_take(&status), ST_OK);
}

static void test_handler_sees_errors_latched_before_its_packet(void)
{
    setup(0);
    proto_port_isr_byte(&port, 'x');
    isr_packet(MY_ID, 'e', NULL, 0);
    proto_port_poll(&port);
    CHECK_EQ(calls, 1);
    CHECK_EQ(status_when_called, ST_OUT_OF_SEQUENCE);
}

void run_port_tests(void)
{
    RUN_TEST(test_queued_packet_reaches_handler_only_at_poll);
    RUN_TEST(test_broadcast_packet_reaches_handler);
    RUN_TEST(test_packet_for_other_id_is_dropped_without_error);
    RUN_TEST(test_bad_checksum_for_other_id_is_latched);
    RUN_TEST(test_dispatch_errors_are_latched);
    RUN_TEST(test_full_queue_reports_minus_11_after_the_queued_entries);
    RUN_TEST(test_overflow_is_reported_before_what_arrived_after_the_loss);
    RUN_TEST(test_queue_overflow_is_reported_once);
    RUN_TEST(test_queue_overflow_aborts_the_packet_open_at_the_loss);
    RUN_TEST(test_fault_marker_on_full_queue_is_a_loss);
    RUN_TEST(test_fault_markers_are_processed_in_order_with_bytes);
    RUN_TEST(test_fault_marker_aborts_a_packet_in_the_queue);
    RUN_TEST(test_last_fault_marker_is_the_latched_status);
    RUN_TEST(test_ticks_are_applied_after_draining_the_queue);
    RUN_TEST(test_pending_ticks_time_out_an_open_packet);
    RUN_TEST(test_tick_count_survives_counter_wrap);
    RUN_TEST(test_status_offset_applies_to_every_latched_error);
    RUN_TEST(test_good_packet_with_offset_latches_nothing);
    RUN_TEST(test_handler_sees_errors_latched_before_its_packet);
    RUN_TEST(test_a_packet_longer_than_the_port_keeps_is_minus_8_plus_offset);
}
