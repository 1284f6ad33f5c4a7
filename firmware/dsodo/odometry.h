/*
 * Dead reckoning for the supervisor: every 10 ms the encoder counts of both wheels since the
 * previous update (the motor controllers' 'A' replies) move the pose, per G. W. Lucas' formulas
 * as the seed article gives them:
 *
 *   S_R = counts_r * ksp_r,  S_L = counts_l * ksp_l           (mm travelled by each wheel)
 *   dtheta = (S_R - S_L) / b,  R = b (S_R + S_L) / (2 (S_R - S_L))
 *   dx = R [sin(theta + dtheta) - sin(theta)],  dy = R [cos(theta) - cos(theta + dtheta)]
 *
 * with a quasi-zero S_min: |S_R - S_L| < S_min is a straight segment (dS = (S_R + S_L)/2 along
 * theta, dtheta = 0), else |S_R + S_L| < S_min is a pivot (dtheta only, x and y unchanged).
 *
 * Frame: x forward at start, y to the left, theta counter-clockwise from +x, kept in [-pi, pi)
 * (pi being the float nearest pi). Right wheel R, left wheel L, axle (wheel distance) b.
 *
 * The arc is computed in the algebraically identical product form
 *   sin(theta + dtheta) - sin(theta) = 2 sin(dtheta / 2) cos(theta + dtheta / 2)
 *   cos(theta) - cos(theta + dtheta) = 2 sin(dtheta / 2) sin(theta + dtheta / 2)
 * so dx = dS * k * cos(theta + dtheta/2), dy = dS * k * sin(theta + dtheta/2), with
 * dS = (S_R + S_L)/2 = R dtheta and k = sin(dtheta/2) / (dtheta/2) (chord over arc, -> 1).
 * The literal difference of two sines cancels catastrophically in single float: for a nearly
 * straight 10 ms step (dtheta ~ 1e-5 rad) both sines agree in all but their last 2 digits and
 * R is ~1e5 mm, so dx would keep only ~2 significant digits. The product form keeps full float
 * precision for every dtheta and needs no division by S_R - S_L.
 *
 * Why float: the seed computes the odometry with the C30 (XC16) floating-point math library,
 * and the pose needs sin/cos of an angle that accumulates without bound (wrapped here): a
 * fixed-point version would need its own sine tables, a 32-bit angle and careful scaling of
 * mm-per-count constants that differ per wheel in the 4th digit (UMBmark calibration). Cost per
 * 10 ms update: one sinf, one sinf/cosf pair, one division and ~15 float multiply/adds - a few
 * thousand instruction cycles with Microchip's software float (measure on the target), i.e. a
 * few percent of the ~300 000 cycles of a 10 ms period at 30 MIPS.
 *
 * Single float precision (24-bit mantissa) over the 5 m x 5 m field: below 8192 mm one unit in
 * the last place (ulp) is 0.49 um, so each position update rounds by at most 0.25 um; one
 * encoder count of the Rino (0.00506 mm) is ~10 ulp. theta rounds by at most 1.2e-7 rad per
 * update (half an ulp near +-pi), 0.6 um of lateral position at 5 m. These roundings only
 * average out when the steps vary: with equal steps (a constant speed and turn rate) every
 * update rounds the same way and the error grows linearly. Worst case over 60 000 updates
 * (10 minutes): 15 mm of position at 4..5 m from the origin and 7e-3 rad (0.4 deg) of heading
 * while turning at a constant rate; straight runs keep theta exactly (dtheta = 0). Measured in
 * the unit tests: a 1000-step circle of R = 796 mm closes within 0.044 mm (theta off by
 * 2.6e-5 rad), 1000 equal 5 mm steps at 3.8 m lose 0.05 mm - against ~180 mm for the literal
 * sine difference in float. All far below wheel slip and the UMBmark systematic errors; an
 * extra float per coordinate (compensated summation) would remove them if ever needed. The
 * counts convert to float exactly while |counts| < 2^24 per update, which 10 ms never reach.
 *
 * S_min (ODO_S_MIN_MM = 1e-4 mm, 0.1 um): with the product form the straight/pivot cases are
 * shortcuts, not needed for numerical safety, so S_min only has to be smaller than any real
 * wheel difference - otherwise that difference is thrown away on every update and the heading
 * drifts systematically. One Rino encoder count is 0.00506 mm (50 x S_min), so a single count
 * of difference is always kept; a calibrated ksp_r != ksp_l at equal counts n gives
 * n * |ksp_r - ksp_l|, kept down to a 0.0033 % mismatch at 593 counts/10 ms (300 mm/s). What
 * the straight case drops, at most S_min / b = 5.4e-7 rad per update for the Rino's
 * b = 185.2 mm, is of the order of the float resolution of theta itself (2.4e-7 rad near pi).
 * (A round 0.01 mm would be two Rino counts: a drift of one count per update would never
 * reach the heading.)
 */
#ifndef DSODO_ODOMETRY_H
#define DSODO_ODOMETRY_H

#include <stdint.h>

typedef struct {
    float x_mm, y_mm, theta_rad;  /* pose; theta in [-pi, pi) */
    float axle_mm;                /* b */
    float ksp_r, ksp_l;           /* mm per encoder count, right / left */
    float s_min_mm;               /* S_min, default ODO_S_MIN_MM */
} odo_t;

/* The case odo_update() took. */
enum { ODO_STRAIGHT = 1, ODO_PIVOT = 2, ODO_ARC = 3, ODO_STILL = 0 };

#define ODO_S_MIN_MM 1e-4f  /* 0.1 um, 1/50 of a Rino count: see above */

#define ODO_PI 3.14159265f       /* rounds to the float nearest pi */
#define ODO_TWO_PI (2.0f * ODO_PI)

/* Pose 0, 0, 0, distance 0, S_min ODO_S_MIN_MM, the given geometry (see odo_set_geometry). */
void odo_init(odo_t *o, float axle_mm, float ksp_r, float ksp_l);
/* New axle and mm per count ('M'); the pose is kept. An axle that is not > 0 (or NaN) leaves
 * the axle unchanged (the 'M' command's range is 1 um and up). */
void odo_set_geometry(odo_t *o, float axle_mm, float ksp_r, float ksp_l);
/* Set the pose; theta is wrapped to [-pi, pi). */
void odo_set_pose(odo_t *o, float x_mm, float y_mm, float theta_rad);
/* One update with the counts since the previous one; returns the case (ODO_*). Both counts 0:
 * ODO_STILL, nothing changes. With no valid axle (odo_init given axle <= 0) every movement is
 * straight. */
uint8_t odo_update(odo_t *o, int32_t counts_r, int32_t counts_l);
/* theta in degrees x 10, rounded half away from zero, in [-1800, 1800). */
int16_t odo_theta_d10(const odo_t *o);
/* Any angle wrapped to [-pi, pi). */
float odo_wrap_rad(float a);

#endif /* DSODO_ODOMETRY_H */
