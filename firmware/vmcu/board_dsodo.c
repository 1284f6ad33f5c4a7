/*
 * The dsODO supervisor board around its dsPIC30F3013 (seed Table 2): which pins the harness
 * drives and observes by name. The supervisor selects and enables the two motor controllers
 * (chip select and TX enable each), sends them the 1 ms heartbeat, clocks them from OC1 and
 * talks to them on UART1's alternate pins; UART2 is the telemetry link, I2C the main board's
 * bus (driven by the harness's master, LINK_I2C). What surrounds the board is the bench
 * engine's (firmware/engine/, docs/engine.md).
 */

#include "periph.h"
#include "proto_catalog.h"

static const vmcu_board_pin_t inputs[] = {
    {"obstacle", "RB0"}, /* AN0/CN2: the obstacle sensor */
};

static const vmcu_board_output_t outputs[] = {
    {"cs1", "RB1", 0},   /* generic chip select 1 (pin 3) */
    {"txen1", "RB2", 0}, /* TX enable 1 (pin 4) */
    {"cs2", "RB3", 0},   /* generic chip select 2 (pin 5) */
    {"txen2", "RB4", 0}, /* TX enable 2 (pin 6) */
    {"hb", "RB5", 0},    /* 1 ms heartbeat to both motor controllers (pin 7) */
    {"led2", "RB6", 0},  /* pin 26 */
    {"led1", "RB9", 0},  /* pin 23 */
    {"clk", "RB8", 0},   /* OC1 (pin 24): 7.3728 MHz for the motor controllers, "driven" */
    {"tx", "RC13", 1},   /* U1ATX (pin 11) to both motor controllers: "driven" or "z" */
    {"tx2", "RF5", 1},   /* U2TX (pin 21), telemetry: "driven" or "z" */
};

vmcu_encoder_t *vmcu_board_encoder[2] = {NULL, NULL};

static void wire(void)
{
    vmcu_device.uart(1)->wired_alt = 1; /* U1ATX/U1ARX, pins 11/12 */
}

const vmcu_board_t vmcu_board = {
    .name = "dsodo",
    .fcy_hz = PROTO_FCY_HZ, /* 7.3728 MHz x 16 PLL / 4 */
    .inputs = inputs,
    .ninputs = sizeof inputs / sizeof inputs[0],
    .outputs = outputs,
    .noutputs = sizeof outputs / sizeof outputs[0],
    .wire = wire,
};
