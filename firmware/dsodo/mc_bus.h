/*
 * UART1, the supervisor's side of the motor-controller bus (seed: "The supervisor drives both
 * MCs through the UART1 communication port"; docs/dsodo.md "The motor-controller bus").
 *
 * Both controllers hear everything the supervisor sends; their TX pins share one return wire
 * and drive it only while their TX enable (RB2 / RB4 -> their INT1) is high, and a controller
 * keeps a reply in its buffer until then. So the bus runs one transaction at a time, and
 * holds no queue of requests: whenever it is free it asks motors.c for the next one
 * (motors_next_request), which makes it from its state (the bring-up step, the poll that is
 * due, a wheel setpoint not yet sent, a K or L to forward). A request without a reply (W, K,
 * L, I, H) is done once its bytes are out; a request that expects replies names the
 * controllers that answer (`answer`, a bit per line, answered in line order). The TX enable of the first rises MC_GUARD_CYCLES after the request
 * starts (no controller can answer before the request is complete); each reply in (or
 * MC_REPLY_TIMEOUT_TICKS without one) lowers it, and the next controller's enable rises
 * MC_GUARD_CYCLES later, so two controllers never drive the wire at once.
 *
 * A broadcast `A` answered by both (MC_BOTH) is the 10 ms poll: both controllers parse the
 * same bytes at the same instant, so their counts end at the same heartbeat (seed: "Speed and
 * position measurements are executed simultaneously by both MCs"); two unicast polls would
 * pair counts 3 ms apart, which the odometry reads as a turn while the robot drives straight.
 */
#ifndef MC_BUS_H
#define MC_BUS_H

#include <stdint.h>

#include "board.h"
#include "proto.h"

/* Layer-2 entries of the return wire (docs/dsodo.md "Memory budget"): 8 bytes arrive in
 * 1.4 ms at 57600 baud, while the main loop drains the queue after every interrupt (a power
 * of two, PROTO_QUEUE_SIZE_OK). A full queue loses bytes and reports rx_queue_overflow (-11);
 * the reply then times out (-2). */
#define MC_BUS_RX_QUEUE 8u
#define MC_NO_REPLY 0x00u         /* `answer` of a request nobody answers */
#define MC_LINE(line) ((uint8_t)(1u << (line)))
#define MC_BOTH ((uint8_t)(MC_LINE(MC_RIGHT) | MC_LINE(MC_LEFT)))
#define MC_REQUEST_MAX MC_REQ_LEN_MAX /* data bytes of the longest request (K: 6) */
#define MC_REPLY_TIMEOUT_TICKS 5u /* ticks a reply may take once its TX enable is up: a
                                     13-byte reply is 2.3 ms at 57600 baud */
#define MC_GUARD_CYCLES ((FCY_HZ * 20UL + 500000UL) / 1000000UL) /* 20 us between enables */
#define MC_BUS_BRG ((uint16_t)((FCY_HZ + 8UL * PROTO_BAUD) / (16UL * PROTO_BAUD) - 1UL))

extern volatile uint16_t mc_bus_timeouts; /* replies that never came (debug) */

/* A request for the bus. */
typedef struct {
    uint8_t answer;            /* MC_LINE() bits of the controllers that reply, MC_NO_REPLY */
    uint8_t id, cmd, n;
    uint8_t data[MC_REQUEST_MAX];
} mc_request_t;

/* UART1 on its alternate pins, the TX enables and chip selects low. */
void mc_bus_init(void);
/* The ID each line's controller answers with (replies are matched by it). */
void mc_bus_set_id(uint8_t line, uint8_t id);
/* No transaction in flight and the last request's bytes out. */
uint8_t mc_bus_idle(void);
/* Main loop: frame received bytes, match the reply, decide timeouts, start the next request
 * when the bus is free. */
void mc_bus_service(void);
/* The 1 ms tick (TMR1 ISR). */
void mc_bus_isr_tick(void);
/* The guard between two TX enables is over (TMR2 ISR, timebase_guard). */
void mc_bus_isr_guard(void);
/* Drive a controller's chip select. */
void mc_bus_select(uint8_t line, uint8_t level);
ISR(_U1RXInterrupt);
ISR(_U1TXInterrupt);

/* What the bus asks of its user (motors.c) and reports to it. The next request when the bus
 * is free: 1 and *r, 0 when nothing is due (n <= MC_REQUEST_MAX). */
uint8_t motors_next_request(mc_request_t *r);
void motors_on_reply(uint8_t line, const proto_rx_t *pkt);
void motors_on_timeout(uint8_t line, uint8_t cmd);

#endif /* MC_BUS_H */
