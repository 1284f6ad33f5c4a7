/* Timed input lines: accepted forms, and every kind of bad line refused before it acts. */
#include <string.h>

#include "../timed_input.h"
#include "capture.h"
#include "decode_suites.h"
#include "tests/unit_test.h"

static decode_session_t s;
static char err[256];

static void start(void)
{
    decode_session_init(&s, capture_start(1), NULL, 0, 0, PROTO_MAX_DATA);
    err[0] = '\0';
}

/* Apply one line (copied: timed_line decodes in place). */
static int line(const char *text)
{
    static char buf[512];
    size_t n = strlen(text);

    memcpy(buf, text, n);
    return timed_line(&s, buf, n, err, sizeof err);
}

/* The line must be refused with a message containing want, and change nothing. */
static int refused(const char *text, const char *want)
{
    uint64_t offset = s.offset;
    uint64_t now = s.now_us;
    unsigned long out = capture_len();

    return line(text) == -1 && strstr(err, want) != NULL && s.offset == offset &&
           s.now_us == now && capture_len() == out;
}

static void test_bytes_line_applies_bytes_at_its_time(void)
{
    start();
    CHECK_EQ(line("{\"t_us\": 1500, \"hex\": \"40315703012cf8\"}"), 1);
    CHECK_STR(capture_text(),
              "{\"event\": \"packet\", \"offset\": 0, \"t_us\": 1500, \"id\": \"1\", "
              "\"cmd\": \"W\", \"data\": \"012c\"}\n");
}

static void test_keys_in_any_order_and_any_json_whitespace(void)
{
    start();
    CHECK_EQ(line(" {\t\"hex\" :\"41\" ,\"t_us\":7 }\r"), 1);
    CHECK_EQ(s.now_us, 7);
    CHECK_EQ(s.offset, 1);
}

static void test_blank_line_is_skipped(void)
{
    start();
    CHECK_EQ(line(""), 0);
    CHECK_EQ(line("  \t\r"), 0);
    CHECK_EQ(line("\x0c\x0b\x1f"), 0); /* blank to Python's str.strip() too */
}

static void test_time_only_line_lets_a_packet_time_out(void)
{
    start();
    CHECK_EQ(line("{\"t_us\": 0, \"hex\": \"40\"}"), 1);
    CHECK_EQ(line("{\"t_us\": 9000}"), 1);
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 0, \"t_us\": 5000, \"code\": -2, "
              "\"name\": \"timeout\"}\n");
}

static void test_fault_lines_report_their_codes(void)
{
    start();
    CHECK_EQ(line("{\"t_us\": 1, \"fault\": \"framing\", \"hex\": \"55\"}"), 1);
    CHECK_EQ(line("{\"t_us\": 2, \"fault\": \"overrun\"}"), 1);
    CHECK_EQ(line("{\"fault\": \"rx_queue_overflow\", \"t_us\": 3}"), 1);
    CHECK_STR(capture_text(),
              "{\"event\": \"error\", \"offset\": 0, \"t_us\": 1, \"code\": -3, "
              "\"name\": \"framing\"}\n"
              "{\"event\": \"error\", \"offset\": 1, \"t_us\": 2, \"code\": -4, "
              "\"name\": \"overrun\"}\n"
              "{\"event\": \"error\", \"offset\": 1, \"t_us\": 3, \"code\": -11, "
              "\"name\": \"rx_queue_overflow\"}\n");
}

static void test_equal_times_are_allowed_and_decreasing_refused(void)
{
    start();
    CHECK_EQ(line("{\"t_us\": 9100}"), 1);
    CHECK_EQ(line("{\"t_us\": 9100}"), 1);
    CHECK(refused("{\"t_us\": 9000, \"hex\": \"40\"}",
                  "times must not decrease (9000 after 9100)"));
    CHECK(refused("{\"t_us\": 9099}", "times must not decrease (9099 after 9100)"));
}

static void test_missing_t_us_is_refused(void)
{
    start();
    CHECK(refused("{\"hex\": \"40\"}", "missing \"t_us\""));
    CHECK(refused("{}", "missing \"t_us\""));
}

static void test_t_us_must_be_a_non_negative_integer(void)
{
    start();
    CHECK(refused("{\"t_us\": -5}", "non-negative integer"));
    CHECK(refused("{\"t_us\": 1.5}", "non-negative integer"));
    CHECK(refused("{\"t_us\": 1e3}", "non-negative integer"));
    CHECK(refused("{\"t_us\": \"10\"}", "non-negative integer, not a string"));
    CHECK(refused("{\"t_us\": true}", "non-negative integer"));
    CHECK(refused("{\"t_us\": 99999999999999999999}", "too large"));
    CHECK_EQ(line("{\"t_us\": -0}"), 1);
}

static void test_unknown_key_is_refused(void)
{
    start();
    CHECK(refused("{\"t_us\": 1, \"bytes\": \"40\"}", "unknown key \"bytes\""));
}

static void test_repeated_key_keeps_its_last_value(void)
{
    start();
    CHECK_EQ(line("{\"t_us\": 1, \"t_us\": 2, \"hex\": \"zz\", \"hex\": \"40\"}"), 1);
    CHECK_EQ(s.now_us, 2);
    CHECK_EQ(proto_rx_open(&s.rx), 1);
}

static void test_null_fault_means_no_fault(void)
{
    start();
    CHECK_EQ(line("{\"t_us\": 1, \"fault\": null, \"hex\": \"4031\"}"), 1);
    CHECK_EQ(s.offset, 2);
    CHECK_STR(capture_text(), "");
}

static void test_framing_needs_exactly_one_byte(void)
{
    start();
    CHECK(refused("{\"t_us\": 1, \"fault\": \"framing\"}", "exactly one byte"));
    CHECK(refused("{\"t_us\": 1, \"fault\": \"framing\", \"hex\": \"\"}", "exactly one byte"));
    CHECK(refused("{\"t_us\": 1, \"fault\": \"framing\", \"hex\": \"5555\"}",
                  "exactly one byte"));
}

static void test_overrun_and_queue_overflow_take_no_bytes(void)
{
    start();
    CHECK(refused("{\"t_us\": 1, \"fault\": \"overrun\", \"hex\": \"55\"}", "takes no \"hex\""));
    CHECK(refused("{\"t_us\": 1, \"fault\": \"rx_queue_overflow\", \"hex\": \"\"}",
                  "takes no \"hex\""));
}

static void test_unknown_fault_is_refused(void)
{
    start();
    CHECK(refused("{\"t_us\": 1, \"fault\": \"parity\"}", "unknown fault \"parity\""));
    CHECK(refused("{\"t_us\": 1, \"fault\": 3}", "\"fault\" must be a string"));
}

static void test_bad_hex_is_refused_with_its_position(void)
{
    start();
    CHECK(refused("{\"t_us\": 1, \"hex\": \"40x1\"}", "non-hex character at position 2"));
    CHECK(refused("{\"t_us\": 1, \"hex\": \"403\"}", "odd number of hex digits (3)"));
    CHECK(refused("{\"t_us\": 1, \"hex\": \"40 3\"}", "odd number of hex digits (3)"));
    CHECK_EQ(line("{\"t_us\": 1, \"hex\": \"40 31\"}"), 1);
    CHECK_EQ(s.offset, 2);
    CHECK(refused("{\"t_us\": 1, \"hex\": 40}", "\"hex\" must be a string"));
}

static void test_syntax_errors_name_the_column(void)
{
    start();
    CHECK(refused("[1]", "column 1: expected '{'"));
    CHECK(refused("{\"t_us\" 1}", "column 9: expected ':'"));
    CHECK(refused("{\"t_us\": 1", "column 11: expected ',' or '}'"));
    CHECK(refused("{\"t_us\": 1} x", "column 13: unexpected text"));
    CHECK(refused("{\"t_us\": 1, \"hex\": \"40}", "unterminated string"));
    CHECK(refused("{t_us: 1}", "expected a key"));
    CHECK(refused("{\"t_us\": 01}", "leading zero"));
    CHECK(refused("{\"t_us\": 1, \"hex\": null}", "\"hex\" must be a string, not null"));
    CHECK(refused("{\"t_us\": false}", "non-negative integer, not true or false"));
    CHECK(refused("\x0c{\"t_us\": 1}", "column 1: expected '{'"));
    CHECK(refused("{\"t_us\": 1,}", "expected a key"));
}

static void test_json_escapes_in_strings_are_decoded(void)
{
    start();
    CHECK_EQ(line("{\"t_\\u0075s\": 3, \"hex\": \"\\u0034\\u0031\"}"), 1);
    CHECK_EQ(s.now_us, 3);
    CHECK(strstr(capture_text(), "\"offset\": 0, \"t_us\": 3, \"code\": -5") != NULL);
    /* U+0134 is not the digit '4' even though its low byte is. */
    CHECK(refused("{\"t_us\": 3, \"hex\": \"\\u0134\\u0131\"}", "non-hex character"));
}

static void test_bad_line_after_good_ones_keeps_their_events(void)
{
    start();
    CHECK_EQ(line("{\"t_us\": 0, \"hex\": \"40\"}"), 1);
    /* This line would apply ticks up to 9000 (a timeout) if it were not refused first. */
    CHECK(refused("{\"t_us\": 9000, \"hex\": \"4\"}", "odd number"));
    CHECK_STR(capture_text(), "");
    CHECK_EQ(proto_rx_open(&s.rx), 1);
}

void run_timed_tests(void)
{
    RUN_TEST(test_bytes_line_applies_bytes_at_its_time);
    RUN_TEST(test_keys_in_any_order_and_any_json_whitespace);
    RUN_TEST(test_blank_line_is_skipped);
    RUN_TEST(test_time_only_line_lets_a_packet_time_out);
    RUN_TEST(test_fault_lines_report_their_codes);
    RUN_TEST(test_equal_times_are_allowed_and_decreasing_refused);
    RUN_TEST(test_missing_t_us_is_refused);
    RUN_TEST(test_t_us_must_be_a_non_negative_integer);
    RUN_TEST(test_unknown_key_is_refused);
    RUN_TEST(test_repeated_key_keeps_its_last_value);
    RUN_TEST(test_null_fault_means_no_fault);
    RUN_TEST(test_framing_needs_exactly_one_byte);
    RUN_TEST(test_overrun_and_queue_overflow_take_no_bytes);
    RUN_TEST(test_unknown_fault_is_refused);
    RUN_TEST(test_bad_hex_is_refused_with_its_position);
    RUN_TEST(test_syntax_errors_name_the_column);
    RUN_TEST(test_json_escapes_in_strings_are_decoded);
    RUN_TEST(test_bad_line_after_good_ones_keeps_their_events);
}
