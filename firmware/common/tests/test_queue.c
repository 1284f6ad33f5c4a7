/* Layer-2 circular queue: empty, full, order, wrap-around, where a loss is reported. */
#include <string.h>

#include "proto.h"
#include "test_suites.h"
#include "unit_test.h"

#define SIZE 128u
#define CAPACITY ((int)SIZE - 1)

static proto_queue_t q;
static volatile uint16_t storage[SIZE];

static void test_new_queue_is_empty(void)
{
    uint16_t e = 0x1234;

    proto_queue_init(&q, storage, SIZE);
    CHECK_EQ(proto_queue_get(&q, &e), 0);
    CHECK_EQ(e, 0x1234); /* untouched when there is nothing */
}

static void test_queue_returns_entries_in_arrival_order(void)
{
    uint16_t e;

    proto_queue_init(&q, storage, SIZE);
    CHECK_EQ(proto_queue_put(&q, 'a'), 1);
    CHECK_EQ(proto_queue_put(&q, 'b'), 1);
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(e, 'a');
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(e, 'b');
    CHECK_EQ(proto_queue_get(&q, &e), 0);
}

static void test_queue_holds_size_minus_one_entries(void)
{
    int i;

    proto_queue_init(&q, storage, SIZE);
    for (i = 0; i < CAPACITY; i++) {
        CHECK_EQ(proto_queue_put(&q, (uint16_t)i), 1);
    }
    CHECK_EQ(proto_queue_put(&q, 0xaa), 0);
}

static void test_full_queue_drops_new_entry_and_keeps_old_ones(void)
{
    uint16_t e;
    int i;

    proto_queue_init(&q, storage, SIZE);
    for (i = 0; i < CAPACITY; i++) {
        proto_queue_put(&q, (uint16_t)(i & 0xff));
    }
    CHECK_EQ(proto_queue_put(&q, 0x1ff), 0);
    for (i = 0; i < CAPACITY; i++) {
        CHECK_EQ(proto_queue_get(&q, &e), 1);
        CHECK_EQ(e, i & 0xff);
    }
    /* the lost entry is reported once, where it would have been */
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(e, PROTO_Q_FAULT_ENTRY(ST_RX_QUEUE_OVERFLOW));
    CHECK_EQ(proto_queue_get(&q, &e), 0);
}

static void test_a_loss_is_reported_between_the_entries_before_and_after_it(void)
{
    uint16_t e;
    int i;

    proto_queue_init(&q, storage, SIZE);
    for (i = 0; i < CAPACITY; i++) {
        proto_queue_put(&q, 1);
    }
    CHECK_EQ(proto_queue_put(&q, 2), 0); /* lost, */
    CHECK_EQ(proto_queue_put(&q, 3), 0); /* and so is this one: one report for both */
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(e, 1);
    CHECK_EQ(proto_queue_put(&q, 4), 1); /* room again: queued after the gap */
    for (i = 1; i < CAPACITY; i++) {
        CHECK_EQ(proto_queue_get(&q, &e), 1);
        CHECK_EQ(e, 1);
    }
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(e, PROTO_Q_FAULT_ENTRY(ST_RX_QUEUE_OVERFLOW));
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(e, 4);
    CHECK_EQ(proto_queue_get(&q, &e), 0);
}

static void test_a_small_queue_holds_its_size_minus_one(void)
{
    static volatile uint16_t small[4];
    uint16_t e;

    CHECK(PROTO_QUEUE_SIZE_OK(4u));
    CHECK(!PROTO_QUEUE_SIZE_OK(12u));
    CHECK(!PROTO_QUEUE_SIZE_OK(1u));
    proto_queue_init(&q, small, 4);
    CHECK_EQ(proto_queue_put(&q, 'a'), 1);
    CHECK_EQ(proto_queue_put(&q, 'b'), 1);
    CHECK_EQ(proto_queue_full(&q), 0);
    CHECK_EQ(proto_queue_put(&q, 'c'), 1);
    CHECK_EQ(proto_queue_full(&q), 1);
    CHECK_EQ(q.lost, 0); /* asking loses nothing */
    CHECK_EQ(proto_queue_put(&q, 'd'), 0);
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(e, 'a');
    CHECK_EQ(proto_queue_put(&q, 'e'), 1);
    CHECK_EQ(small[3], 'e');
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(proto_queue_put(&q, 'f'), 1); /* wraps within the 4 slots */
    CHECK_EQ(small[0], 'f');
}

static void test_queue_frees_a_slot_per_get_when_full(void)
{
    uint16_t e;
    int i;

    proto_queue_init(&q, storage, SIZE);
    for (i = 0; i < CAPACITY; i++) {
        proto_queue_put(&q, 1);
    }
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(proto_queue_put(&q, 2), 1);
    CHECK_EQ(proto_queue_put(&q, 3), 0);
    CHECK_EQ(q.lost, 1);
}

static void test_queue_keeps_order_across_many_wrap_arounds(void)
{
    uint16_t next_in = 0;
    uint16_t next_out = 0;
    uint16_t e;
    int round;
    int i;

    proto_queue_init(&q, storage, SIZE);
    /* Batches of 37 (coprime with the size) put the wrap point everywhere. */
    for (round = 0; round < 50; round++) {
        for (i = 0; i < 37; i++) {
            CHECK_EQ(proto_queue_put(&q, next_in), 1);
            next_in++;
        }
        while (proto_queue_get(&q, &e)) {
            CHECK_EQ(e, next_out);
            next_out++;
        }
    }
    CHECK_EQ(next_out, 50 * 37);
}

static void test_queue_carries_fault_markers_apart_from_bytes(void)
{
    uint16_t e;

    proto_queue_init(&q, storage, SIZE);
    proto_queue_put(&q, 0xff);
    proto_queue_put(&q, PROTO_Q_FAULT_ENTRY(ST_FRAMING));
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK_EQ(e & PROTO_Q_FAULT, 0);
    CHECK_EQ(proto_queue_get(&q, &e), 1);
    CHECK(e & PROTO_Q_FAULT);
    CHECK_EQ((int8_t)(uint8_t)e, ST_FRAMING);
}

void run_queue_tests(void)
{
    RUN_TEST(test_new_queue_is_empty);
    RUN_TEST(test_queue_returns_entries_in_arrival_order);
    RUN_TEST(test_queue_holds_size_minus_one_entries);
    RUN_TEST(test_full_queue_drops_new_entry_and_keeps_old_ones);
    RUN_TEST(test_a_loss_is_reported_between_the_entries_before_and_after_it);
    RUN_TEST(test_a_small_queue_holds_its_size_minus_one);
    RUN_TEST(test_queue_frees_a_slot_per_get_when_full);
    RUN_TEST(test_queue_keeps_order_across_many_wrap_arounds);
    RUN_TEST(test_queue_carries_fault_markers_apart_from_bytes);
}
