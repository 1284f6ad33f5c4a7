/*
 * The navigation cycle (seed, Figure 3; docs/dsodo.md "Navigation"): once per poll cycle, when
 * both controllers' encoder counts are in, dead reckoning by odometry, the field map, the
 * obstacle sensor, the distance PID (every 5th cycle: 50 ms), the angle PID (10 ms), the
 * sequencer, and the wheel setpoints for the controllers.
 */
#ifndef ROBOT_H
#define ROBOT_H

#include <stdint.h>

#include "fieldmap.h"
#include "nav.h"
#include "odometry.h"
#include "sequencer.h"

#define ROBOT_DISTANCE_EVERY 5u    /* poll cycles per distance-PID run: 50 ms */
#define ROBOT_SENSOR_AHEAD_MM 250  /* where an obstacle the sensor reports is put on the map */

extern odo_t robot_odo;
extern fieldmap_t robot_map;
extern nav_t robot_nav;
extern seq_t robot_seq;
extern uint8_t robot_obstacle;       /* the sensor's level at the last cycle */
extern uint8_t robot_start_pending;  /* `#` received: the sequence starts with the next cycle */
extern int16_t robot_pulses_r, robot_pulses_l; /* counts of the last cycle */
extern uint16_t robot_cycles;
extern int16_t robot_x_mm, robot_y_mm, robot_theta_d10; /* the pose, rounded, for telemetry */

/* Pose at the origin, default geometry, empty map, navigation stopped. */
void robot_init(void);
/* One navigation cycle with the counts of both wheels since the previous one. */
void robot_cycle(uint32_t now_ms, int32_t counts_r, int32_t counts_l, uint8_t obstacle);
/* Stop: the sequencer aborted, the navigation in mode STOP (wheel setpoints 0 at once). */
void robot_stop(void);
/* Load new odometry constants (the `M` command's units). */
void robot_set_geometry(int32_t axle_um, int32_t ksp_r_e9, int32_t ksp_l_e9);

#endif /* ROBOT_H */
