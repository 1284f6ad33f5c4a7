/*
 * The dsPID motor-controller board around its dsPIC30F4012 (seed Table 1,
 * docs/firmware-contract.md "Board wiring"): which pins the harness drives and observes by
 * name, the encoder on QEA/QEB and (again) IC2, and the analog references. What surrounds the
 * board (the supervisor's heartbeat, TX enable and chip select, the motor, its encoder and
 * current sense) is the bench engine's (firmware/engine/, docs/engine.md).
 */

#include "periph.h"
#include "proto_catalog.h"

static const vmcu_board_pin_t inputs[] = {
    {"heartbeat", "RE8"}, /* INT0, rising edge every 1 ms from the supervisor */
    {"txen", "RD0"},      /* INT1, high: this MC may drive TX */
    {"cs", "RB3"},        /* CN5, high: selected */
};

static const vmcu_board_output_t outputs[] = {
    {"led1", "RE3", 0},
    {"led2", "RE4", 0},
    {"hbridge", "RE2", 0},
    {"tx", "RC13", 1}, /* U1ATX: "driven" or "z" */
};

static vmcu_encoder_t encoder;
vmcu_encoder_t *vmcu_board_encoder[2] = {&encoder, NULL};

/* Analog levels of the board (microvolts); the current sense on AN1 reads 1.000 V per A of
 * motor current (the engine's plant drives it). */
#define VREF_PLUS_UV 4096000 /* 4.096 V reference on AN0/VREF+ */
#define AVDD_UV 5000000

static void board_reset(void *ctx)
{
    (void)ctx;
    vmcu_analog_uv[VMCU_AN_VREFP] = VREF_PLUS_UV;
    vmcu_analog_uv[0] = VREF_PLUS_UV; /* AN0 is the VREF+ pin */
    vmcu_analog_uv[VMCU_AN_AVDD] = AVDD_UV;
    vmcu_analog_uv[VMCU_AN_VREFN] = 0;
}

static void wire(void)
{
    vmcu_encoder_init(&encoder, "encoder");
    vmcu_pin_t *qea = vmcu_pin_find("RB4"), *qeb = vmcu_pin_find("RB5");
    vmcu_pin_t *ic2 = vmcu_pin_find("RD1");
    qea->encoder = &encoder;
    qeb->encoder = &encoder;
    qeb->encoder_b = 1;
    ic2->encoder = &encoder; /* IC2 is wired in parallel with QEA */
    vmcu_device.uart(1)->wired_alt = 1; /* U1ATX/U1ARX, pins 11/12 */
    vmcu_on_power_on(board_reset, NULL);
}

const vmcu_board_t vmcu_board = {
    .name = "dspid",
    .fcy_hz = PROTO_FCY_HZ, /* 7.3728 MHz x 16 PLL / 4 */
    .inputs = inputs,
    .ninputs = sizeof inputs / sizeof inputs[0],
    .outputs = outputs,
    .noutputs = sizeof outputs / sizeof outputs[0],
    .wire = wire,
};
