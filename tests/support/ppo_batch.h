#pragma once
// Random experience for PPO tests: standardised observations (the state part with mean 1 and
// std 3), actions and advantages, behaviour policy N(0, 1), returns around 5.
#include <algorithm>
#include <cstdint>
#include <random>

#include "learner/ppo.h"
#include "sim/observation_layout.h"

namespace navrl::learner {

inline PpoBatch synthetic_batch(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.f, 1.f);
  PpoBatch b;
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < kObsDim; ++k) b.obs.push_back(k < kStateDim ? 3.f * g(rng) + 1.f : g(rng));
    for (int k = 0; k < kActionDim; ++k) {
      b.action.push_back(g(rng));
      b.old_mu.push_back(0.f);
      b.old_log_std.push_back(0.f);
    }
    b.old_log_prob.push_back(-2.f);
    b.old_value.push_back(g(rng));
    b.advantage.push_back(g(rng));
    b.returns.push_back(5.f + g(rng));
  }
  return b;
}

// Fills b.obs_mirror (ppo.mirror_coef) with each row's mirror image: the state's by the sign
// table, the latent's stood in for by the latent reversed (a fixed reordering, as flipping
// the image is a fixed map of it). A recurrent batch's mirror start states are its start
// states (any state the policy could have on the mirror images).
inline void add_mirror_images(PpoBatch& b) {
  b.rnn_h0_mirror = b.rnn_h0;
  b.obs_mirror.resize(b.obs.size());
  for (std::size_t r = 0; r < b.size(); ++r) {
    const float* o = b.obs.data() + r * kObsDim;
    float* m = b.obs_mirror.data() + r * kObsDim;
    mirror_states(o, 1, m);
    std::reverse_copy(o + kStateDim, o + kObsDim, m + kStateDim);
  }
}

}  // namespace navrl::learner
