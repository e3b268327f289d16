#pragma once
// The sizes of the observation and the action, defined once for the simulator, the
// networks, the experience messages and the learner:
//   o_t = [ s_t | z_t ]   s_t: the state, thesis eq. 4.2/4.3 (fields in sim/task.h)
//                         z_t: the VAE's mu of the depth image, thesis §5.2 / appendix B
//   a_t = (u, w, r)       body-x velocity, body-z velocity, yaw rate, in [-1, 1] (sim/task.h
//                         scales them, DESIGN.md §4)
// The chunk tensors that carry them are laid out in idl/experience_chunk.idl.

#include <algorithm>

namespace navrl {

inline constexpr int kStateDim = 13;
inline constexpr int kLatentDim = 64;
inline constexpr int kObsDim = kStateDim + kLatentDim;  // 77, the actor-critic's input
inline constexpr int kActionDim = 3;

// obs[n][kObsDim] = [ state[n][kStateDim] | latent[n][kLatentDim] ], row by row.
inline void assemble_observations(const float* state, const float* latent, int n, float* obs) {
  for (int i = 0; i < n; ++i) {
    std::copy_n(state + i * kStateDim, kStateDim, obs + i * kObsDim);
    std::copy_n(latent + i * kLatentDim, kLatentDim, obs + i * kObsDim + kStateDim);
  }
}

}  // namespace navrl
