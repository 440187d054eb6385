/* SPDX-License-Identifier: MIT */
/* The observation an exported nasrl policy expects, built from what the Crazyflie firmware
 * knows, exactly as env::bullet::QuadrotorWithGoalShift builds it in simulation (see
 * docs/guide/deploy_reference.md), and the actions mapped to motor thrust fractions. Plain C
 * without firmware headers, so that the host tests compile it against the simulator. */
#ifndef NASRL_OBSERVATION_H
#define NASRL_OBSERVATION_H

#define NASRL_OBS_DIM 18
#define NASRL_ACT_DIM 4

/* One control step's inputs, in the units and frames of the firmware's state_t, sensorData_t
 * and setpoint_t (world frame z up; body frame x forward, y left, z up). */
typedef struct {
  float position[3];   /* state->position, m, world */
  float velocity[3];   /* state->velocity, m/s, world */
  float quaternion[4]; /* state->attitudeQuaternion in its member order x, y, z, w; body -> world */
  float gyro[3];       /* sensors->gyro, deg/s, body */
  float goal[3];       /* setpoint->position, m, world */
} nasrl_input;

/* The goal shift's integral of the position error, per axis, and whether a step has been
 * observed since the reset (the simulator does not integrate the error it resets to). */
typedef struct {
  float integral[3];
  int started;
} nasrl_goal_shift;

/* obs = [position - goal, velocity, R row-major, body rates in rad/s]: Quadrotor's observation. */
void nasrl_observation(const nasrl_input* input, float obs[NASRL_OBS_DIM]);

/* Zero integral, as at a reset of the simulator (take-off). */
void nasrl_goal_shift_reset(nasrl_goal_shift* shift);

/* QuadrotorWithGoalShift's step on an observation from nasrl_observation: after the first step,
 * I <- clip(I + 0.01 clip(e, +-0.25), +-1) per axis from e = obs[0..2]; then obs[0..2] = e + 0.5 I.
 */
void nasrl_goal_shift_apply(nasrl_goal_shift* shift, float obs[NASRL_OBS_DIM]);

/* The policy's actions in [-1, 1] as the thrust fractions (a + 1) / 2 of motors 1..4 (front right,
 * back right, back left, front left: the simulator's and the firmware's order alike). */
void nasrl_thrust_fractions(const float act[NASRL_ACT_DIM], float fractions[NASRL_ACT_DIM]);

#endif /* NASRL_OBSERVATION_H */
