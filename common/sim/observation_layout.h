#pragma once
// The sizes of the observation and the action, defined once for the simulator, the
// networks, the experience messages and the learner:
//   o_t = [ s_t | z_t ]   s_t: the state, thesis eq. 4.2/4.3 (fields in sim/task.h)
//                         z_t: the VAE's mu of the depth image, thesis §5.2 / appendix B
//   a_t = (u, w, r)       body-x velocity, body-z velocity, yaw rate, in [-1, 1] (sim/task.h
//                         scales them, DESIGN.md §4)
// The chunk tensors that carry them are laid out in idl/experience_chunk.idl.

#include <algorithm>
#include <array>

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

// ---- The mirror image (ppo.mirror_coef) ----------------------------------------------------
// The task is symmetric under the reflection M = diag(1, -1, 1) of the world's y axis: the
// mirror image of a world, flown by the mirror image of a flight, is a world and a flight of
// the same kind. In the body frame (the camera sits on the body's x-z plane) the state's
// polar vectors p_GB_B and v_GB_B flip y; the attitude R -> M R M flips the quaternion's x
// and z; the angular velocity, an axial vector (det M) M w, flips x and z. Of the actions
// only the yaw rate changes sign. The depth image flips left-right (flip_columns).
inline constexpr std::array<float, kStateDim> kStateMirrorSign = {1,  -1, 1,      // p_GB_B
                                                                  1,  -1, 1,      // v_GB_B
                                                                  1,  -1, 1, -1,  // q_GB (w x y z)
                                                                  -1, 1,  -1};    // w_GB_B
inline constexpr std::array<float, kActionDim> kActionMirrorSign = {1, 1, -1};    // u, w, r

// Chunks of a run with the mirror loss carry, per step, [ s | z | z_m ]: z_m is the mu of the
// image flipped left-right (idl/experience_chunk.idl).
inline constexpr int kMirrorChunkObsDim = kObsDim + kLatentDim;  // 141

// The mirror image of n states [n][kStateDim].
inline void mirror_states(const float* s, int n, float* out) {
  for (int i = 0; i < n * kStateDim; ++i) out[i] = kStateMirrorSign[i % kStateDim] * s[i];
}

// policy.symmetric: n actions [n][kActionDim] become the mean of themselves and the mirror image
// of `mirror` (the actions for the mirror images), a = (a + S a_m) / 2.
inline void symmetrise_actions(float* a, const float* mirror, int n) {
  for (int i = 0; i < n * kActionDim; ++i) {
    a[i] = 0.5f * (a[i] + kActionMirrorSign[i % kActionDim] * mirror[i]);
  }
}

// n depth images [n][height][width], row-major, flipped left-right into `out` (not in place).
inline void flip_columns(const float* depth, int n, int height, int width, float* out) {
  for (int r = 0; r < n * height; ++r) {
    std::reverse_copy(depth + r * width, depth + (r + 1) * width, out + r * width);
  }
}

}  // namespace navrl
