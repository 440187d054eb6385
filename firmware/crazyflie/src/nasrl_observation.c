/* SPDX-License-Identifier: MIT */
#include "nasrl_observation.h"

/* QuadrotorErrorIntegralOf<shifts_goal>'s constants: control period, clips and gain. */
#define NASRL_CONTROL_DT 0.01f
#define NASRL_ERROR_CLIP 0.25f
#define NASRL_INTEGRAL_CLIP 1.0f
#define NASRL_GOAL_SHIFT_GAIN 0.5f
#define NASRL_RAD_PER_DEG 0.0174532925199432958f

static float nasrl_clip(float value, float bound) {
  return value > bound ? bound : (value < -bound ? -bound : value);
}

void nasrl_observation(const nasrl_input* input, float obs[NASRL_OBS_DIM]) {
  const float x = input->quaternion[0], y = input->quaternion[1], z = input->quaternion[2];
  const float w = input->quaternion[3];
  /* 2 / |q|^2 gives the rotation of a quaternion the estimator left slightly off unit length. */
  const float s = 2.0f / (x * x + y * y + z * z + w * w);
  int k;
  for (k = 0; k < 3; ++k) {
    obs[k] = input->position[k] - input->goal[k];
    obs[3 + k] = input->velocity[k];
    obs[15 + k] = input->gyro[k] * NASRL_RAD_PER_DEG;
  }
  obs[6] = 1.0f - s * (y * y + z * z);
  obs[7] = s * (x * y - w * z);
  obs[8] = s * (x * z + w * y);
  obs[9] = s * (x * y + w * z);
  obs[10] = 1.0f - s * (x * x + z * z);
  obs[11] = s * (y * z - w * x);
  obs[12] = s * (x * z - w * y);
  obs[13] = s * (y * z + w * x);
  obs[14] = 1.0f - s * (x * x + y * y);
}

void nasrl_goal_shift_reset(nasrl_goal_shift* shift) {
  int k;
  for (k = 0; k < 3; ++k) shift->integral[k] = 0.0f;
  shift->started = 0;
}

void nasrl_goal_shift_apply(nasrl_goal_shift* shift, float obs[NASRL_OBS_DIM]) {
  int k;
  for (k = 0; k < 3; ++k) {
    if (shift->started) {
      const float step = NASRL_CONTROL_DT * nasrl_clip(obs[k], NASRL_ERROR_CLIP);
      shift->integral[k] = nasrl_clip(shift->integral[k] + step, NASRL_INTEGRAL_CLIP);
    }
    obs[k] += NASRL_GOAL_SHIFT_GAIN * shift->integral[k];
  }
  shift->started = 1;
}

void nasrl_thrust_fractions(const float act[NASRL_ACT_DIM], float fractions[NASRL_ACT_DIM]) {
  int i;
  for (i = 0; i < NASRL_ACT_DIM; ++i) fractions[i] = 0.5f * (act[i] + 1.0f);
}
