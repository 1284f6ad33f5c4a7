/*
 * dsODO: the supervisor of the dsNavCon board (seed, part 2; docs/dsodo.md).
 *
 * Interrupts do the timing and the bytes; this loop reacts to what they flagged and sleeps in
 * Idle() until the next one: no delay, no busy wait. Per 1 ms tick it runs the motor
 * controllers' bring-up and poll schedule; per poll cycle (both controllers' counts in) the
 * navigation; and whenever bytes came, the commands of telemetry (UART2) and of the main board
 * (I2C). Every pass ends with a check-in: the 1 ms TMR1 ISR clears the watchdog only after one
 * (timebase.c), so a loop that hangs ends in a watchdog reset.
 */
#include "board.h"
#include "commands.h"
#include "i2c_slave.h"
#include "mc_bus.h"
#include "motors.h"
#include "robot.h"
#include "telemetry.h"
#include "timebase.h"

static uint16_t led_phase_ms;

/* LED1: steady while the controllers are brought up, then 200 ms on / 800 ms off; LED2: the
 * latched status is an error, the bring-up failed, or a controller is tripped or without its
 * heartbeat now (on after `e` has cleared the status). */
static void leds_tick(void)
{
    if (motors_state != MOTORS_RUN) {
        LED1_ALIVE = 1;
    } else {
        if (++led_phase_ms >= LED1_PERIOD_MS) {
            led_phase_ms = 0;
        }
        LED1_ALIVE = led_phase_ms < LED1_ON_MS ? 1 : 0;
    }
}

static void leds_status(void)
{
    /* written only on a change (a shadow copy, not a read of LATx): the main loop passes here
     * after every interrupt */
    static uint8_t shown = 0xFF;
    uint8_t on = (odo_status.code < 0 || motors_state == MOTORS_FAILED || motors_fault()) ? 1 : 0;
    if (shown != on) {
        shown = on;
        LED2_ERROR = on;
    }
}

/* Ports and peripherals in a safe order: outputs to their idle levels first, interrupts
 * last, so no ISR runs against a half-configured module. */
static void board_init(void)
{
    INTCON1bits.NSTDIS = 1;      /* no nesting (docs/dsodo.md "Memory budget"): an ISR runs to
                                    its end, the stack holds main and one ISR; the priorities
                                    in board.h order the pending ones */
    ADPCFG = 0xFFFF;             /* every analog-capable pin digital (RB0 is the sensor) */
    LED1_ALIVE = 1;
    LED2_ERROR = 0;
    TRISBbits.TRISB9 = 0;
    TRISBbits.TRISB6 = 0;
    TRISBbits.TRISB0 = 1;
    led_phase_ms = 0;
    commands_init();
    motors_init();
    robot_init();
    mc_bus_init();               /* TX enables and chip selects low */
    telemetry_init();
    i2c_slave_init();
    timebase_init();             /* the heartbeat starts last */
}

/* `*` three times in a row: the RESET instruction, and the firmware starts again from its
 * reset state (RCON.SWR tells main() why). */
static void restart(void)
{
    Reset();
}

/* The host build renames main() (-Dmain=vmcu_firmware_main); the vmcu calls it. */
int main(void);

int main(void)
{
    uint16_t seen;

    board_init();
    seen = timebase_ticks;

    for (;;) {
        timebase_busy_begin();
        mc_bus_service();
        while (seen != timebase_ticks) {
            seen++;
            timebase_uptime_ms++;
            motors_tick(seen);
            telemetry_tick(timebase_uptime_ms);
            leds_tick();
        }
        if (motors_cycle_ready()) {
            motor_t *r = &motors[MC_RIGHT];
            motor_t *l = &motors[MC_LEFT];
            robot_cycle(timebase_uptime_ms, r->fresh ? r->counts : 0, l->fresh ? l->counts : 0,
                        (uint8_t)OBSTACLE_PIN);
            if (motors_take_stop()) {
                robot_stop();    /* a controller tripped: no navigation on one wheel */
            }
            motors_set_speeds(robot_nav.vel_r, robot_nav.vel_l);
        }
        telemetry_poll();
        i2c_slave_poll();
        if (commands_restart) {
            restart();
        }
        mc_bus_service();        /* start what the commands and the cycle queued */
        leds_status();
        timebase_busy_end();
        timebase_checkin();      /* a whole pass: the watchdog may be cleared */
        Idle();
    }
}
