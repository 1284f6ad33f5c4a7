/*
 * Linked into a zero-time build of a node (vmcu/rules.mk, nodes/zero/NAME.so): its firmware
 * was compiled without block and data points, so it cannot take time in the timed mode, and
 * the TIMING request refuses it (timing.c).
 */
#include "vmcu.h"

const int vmcu_zero_time_build = 1;
