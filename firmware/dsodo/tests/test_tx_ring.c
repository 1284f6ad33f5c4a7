/* The transmit ring: whole packets or nothing, any size, wrap-around, encoded packets. */
#include <string.h>

#include "proto.h"
#include "test_cases.h"
#include "tx_ring.h"
#include "unit_test.h"

static uint8_t drain(tx_ring_t *r, uint8_t *out, uint8_t max)
{
    uint8_t n = 0;
    while (n < max && tx_ring_get(r, &out[n])) {
        n++;
    }
    return n;
}

void test_tx_ring_holds_size_minus_one_and_drops_whole_packets(void)
{
    uint8_t buf[10];
    uint8_t out[16];
    static const uint8_t six[6] = {1, 2, 3, 4, 5, 6};
    tx_ring_t r;

    tx_ring_init(&r, buf, sizeof buf);
    CHECK_EQ(tx_ring_room(&r), 9);
    CHECK_EQ(tx_ring_put(&r, six, 6), 1);
    CHECK_EQ(tx_ring_room(&r), 3);
    CHECK_EQ(tx_ring_put(&r, six, 4), 0); /* does not fit whole: nothing of it stored */
    CHECK_EQ(tx_ring_room(&r), 3);
    CHECK_EQ(tx_ring_put(&r, six, 3), 1);
    CHECK_EQ(tx_ring_room(&r), 0);
    CHECK_EQ(drain(&r, out, sizeof out), 9);
    CHECK_MEM(out, 6, six, 6);
    CHECK_MEM(out + 6, 3, six, 3);
    CHECK(tx_ring_empty(&r));
}

void test_tx_ring_wraps_at_any_size(void)
{
    uint8_t buf[7];
    uint8_t out[8];
    uint8_t in[5];
    uint8_t round;
    uint8_t i;
    tx_ring_t r;

    tx_ring_init(&r, buf, sizeof buf);
    for (round = 0; round < 20; round++) { /* 5 of 7: the wrap point moves every round */
        for (i = 0; i < sizeof in; i++) {
            in[i] = (uint8_t)(round * 5u + i);
        }
        CHECK_EQ(tx_ring_put(&r, in, sizeof in), 1);
        CHECK_EQ(tx_ring_room(&r), 1);
        CHECK_EQ(drain(&r, out, sizeof out), sizeof in);
        CHECK_MEM(out, sizeof in, in, sizeof in);
    }
}

void test_tx_ring_packets_are_proto_encode_bytes(void)
{
    uint8_t buf[40];
    uint8_t out[40];
    uint8_t want[PROTO_MAX_PACKET];
    uint8_t filler[30] = {0};
    static const uint8_t data[4] = {0x01, 0x2c, 0xff, 0x40};
    uint8_t n;
    tx_ring_t r;

    tx_ring_init(&r, buf, sizeof buf);
    CHECK_EQ(tx_ring_put(&r, filler, sizeof filler), 1); /* the packet below wraps */
    CHECK_EQ(drain(&r, out, sizeof out), 30);
    CHECK_EQ(tx_ring_put_packet(&r, '1', 'z', data, sizeof data), 1);
    CHECK_EQ(tx_ring_put_packet(&r, '1', 'e', NULL, 0), 1);
    n = proto_encode(want, '1', 'z', data, sizeof data);
    n = (uint8_t)(n + proto_encode(want + n, '1', 'e', NULL, 0));
    CHECK_EQ(drain(&r, out, sizeof out), n);
    CHECK_MEM(out, n, want, n);
}

void test_tx_ring_refuses_a_packet_that_does_not_fit_whole(void)
{
    uint8_t buf[34]; /* a 33-byte packet, no more */
    uint8_t data[29] = {0};
    tx_ring_t r;

    tx_ring_init(&r, buf, sizeof buf);
    CHECK_EQ(tx_ring_put_packet(&r, '1', '$', data, 29), 0); /* 34 bytes */
    CHECK(tx_ring_empty(&r));
    CHECK_EQ(tx_ring_put_packet(&r, '1', '$', data, 28), 1); /* 33 */
    CHECK_EQ(tx_ring_room(&r), 0);
    CHECK_EQ(tx_ring_put_packet(&r, '1', 'e', NULL, 0), 0);
    CHECK_EQ(tx_ring_room(&r), 0);
}
