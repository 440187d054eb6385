/* SPDX-License-Identifier: MIT */
/* Runs the exported policy (bound as the Crazyflie app binds it, nasrl_policy.h) on each of the
 * observations linked in and writes the actions' bits, one line of 4 hex words per observation. */
#include <stdint.h>

#include "nasrl_policy.h"
#include "semihosting.h"

extern const float nasrl_observations[][NASRL_OBS_DIM];
extern const int nasrl_observation_count;

/* Not inlined: its address range is what the instruction count traces. */
void nasrl_policy_step(const float obs[NASRL_OBS_DIM], float act[NASRL_ACT_DIM])
    __attribute__((noinline));
void nasrl_policy_step(const float obs[NASRL_OBS_DIM], float act[NASRL_ACT_DIM]) {
  nasrl_policy_act(obs, act);
}

static void write_bits(const float* values, int count) {
  static const char digits[] = "0123456789abcdef";
  char line[NASRL_ACT_DIM * 9 + 1];
  char* out = line;
  for (int i = 0; i < count; ++i) {
    union {
      float value;
      uint32_t bits;
    } word = {values[i]};
    for (int shift = 28; shift >= 0; shift -= 4) *out++ = digits[(word.bits >> shift) & 0xF];
    *out++ = i + 1 < count ? ' ' : '\n';
  }
  *out = '\0';
  nasrl_write(line);
}

int main(void) {
  for (int n = 0; n < nasrl_observation_count; ++n) {
    float act[NASRL_ACT_DIM];
    nasrl_policy_step(nasrl_observations[n], act);
    write_bits(act, NASRL_ACT_DIM);
  }
  return 0;
}
