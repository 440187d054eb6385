/* SPDX-License-Identifier: MIT */
/* The Crazyflie's out-of-tree controller flying an exported nasrl policy: at 100 Hz (the
 * simulator's control rate) inside the 1 kHz stabilizer loop it builds the observation from the
 * state estimate, the gyro and the position setpoint, shifts the goal by the integral of the
 * position error, and sends the policy's actions as normalised motor forces. Without a position
 * setpoint on all three axes (no take-off yet, a landing's end, the supervisor's null setpoint)
 * the motors stop and the integral restarts at zero, as the simulator's reset does. */
#include <stdbool.h>

#include "controller.h"
#include "stabilizer_types.h"

#include "nasrl_observation.h"
#include "nasrl_policy.h"

_Static_assert(STABILIZER_NR_OF_MOTORS == NASRL_ACT_DIM, "nasrl: one action per motor");

static nasrl_goal_shift goal_shift;

void controllerOutOfTreeInit(void) {
  nasrl_goal_shift_reset(&goal_shift);
}

bool controllerOutOfTreeTest(void) {
  return true;
}

static bool holds_position(const setpoint_t* setpoint) {
  return setpoint->mode.x == modeAbs && setpoint->mode.y == modeAbs && setpoint->mode.z == modeAbs;
}

void controllerOutOfTree(control_t* control, const setpoint_t* setpoint,
                         const sensorData_t* sensors, const state_t* state,
                         const stabilizerStep_t stabilizerStep) {
  control->controlMode = controlModeForce;
  if (!holds_position(setpoint)) {
    int i;
    for (i = 0; i < STABILIZER_NR_OF_MOTORS; ++i) control->normalizedForces[i] = 0.0f;
    nasrl_goal_shift_reset(&goal_shift);
    return;
  }
  /* Between control steps the stabilizer keeps sending the last forces. */
  if (!RATE_DO_EXECUTE(RATE_100_HZ, stabilizerStep)) return;

  const nasrl_input input = {
      .position = {state->position.x, state->position.y, state->position.z},
      .velocity = {state->velocity.x, state->velocity.y, state->velocity.z},
      .quaternion = {state->attitudeQuaternion.x, state->attitudeQuaternion.y,
                     state->attitudeQuaternion.z, state->attitudeQuaternion.w},
      .gyro = {sensors->gyro.x, sensors->gyro.y, sensors->gyro.z},
      .goal = {setpoint->position.x, setpoint->position.y, setpoint->position.z},
  };
  float obs[NASRL_OBS_DIM];
  float act[NASRL_ACT_DIM];
  nasrl_observation(&input, obs);
  nasrl_goal_shift_apply(&goal_shift, obs);
  nasrl_policy_act(obs, act);
  nasrl_thrust_fractions(act, control->normalizedForces);
}
