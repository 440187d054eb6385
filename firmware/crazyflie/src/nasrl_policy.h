/* SPDX-License-Identifier: MIT */
/* The exported policy header named by the build (the Makefile sets NASRL_POLICY_HEADER, its name
 * NASRL_POLICY_NAME and the name in capitals NASRL_POLICY_MACRO from the header's first line),
 * refused unless its sizes are the ones nasrl_observation builds. */
#ifndef NASRL_POLICY_H
#define NASRL_POLICY_H

#include "nasrl_observation.h"

#if !defined(NASRL_POLICY_HEADER) || !defined(NASRL_POLICY_NAME) || !defined(NASRL_POLICY_MACRO)
#error "nasrl: build with the app's Makefile (make POLICY=policy.h), which names the policy header"
#endif

#include NASRL_POLICY_HEADER

#define NASRL_PASTE_(a, b) a##b
#define NASRL_PASTE(a, b) NASRL_PASTE_(a, b)

/* An undefined macro reads as 0 here, so a header without these sizes is refused as well. */
#if NASRL_PASTE(NASRL_POLICY_MACRO, _OBS_DIM) != NASRL_OBS_DIM
#error \
    "nasrl: the policy's NAME_OBS_DIM is not 18: the app builds the 18-entry observation (position - goal with the goal shift, velocity, R, body rates) only; export the policy of an 18-input run"
#endif
#if NASRL_PASTE(NASRL_POLICY_MACRO, _ACT_DIM) != NASRL_ACT_DIM
#error "nasrl: the policy's NAME_ACT_DIM is not 4 (one thrust per motor)"
#endif

static inline void nasrl_policy_act(const float obs[NASRL_OBS_DIM], float act[NASRL_ACT_DIM]) {
  NASRL_PASTE(NASRL_POLICY_NAME, _act)(obs, act);
}

#endif /* NASRL_POLICY_H */
