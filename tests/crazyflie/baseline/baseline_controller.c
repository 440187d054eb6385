/* SPDX-License-Identifier: MIT */
/* The out-of-tree controller that does nothing (motors off): the firmware the app's flash and
 * RAM are measured against (tests/crazyflie/firmware_build.sh). */
#include <stdbool.h>

#include "controller.h"
#include "stabilizer_types.h"

void controllerOutOfTreeInit(void) {}

bool controllerOutOfTreeTest(void) {
  return true;
}

void controllerOutOfTree(control_t* control, const setpoint_t* setpoint,
                         const sensorData_t* sensors, const state_t* state,
                         const stabilizerStep_t stabilizerStep) {
  control->controlMode = controlModeForce;
  for (int i = 0; i < STABILIZER_NR_OF_MOTORS; ++i) control->normalizedForces[i] = 0.0f;
}
