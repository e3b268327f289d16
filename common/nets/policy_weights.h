#pragma once
// The policy's weights in inference form (torch-free), for exports: the actor-critic's
// linear layers and the normaliser statistics of a POLICY blob (nets/policy.h), so that
//   s      = clamp(state, -obs_raw_clip, obs_raw_clip)
//   x      = [ clamp((s - obs_mean) / obs_std, -obs_clip, obs_clip) | latent ]
//   h      = ELU(trunk[2](ELU(trunk[1](ELU(trunk[0](x))))))          (ELU alpha 1)
//   mean   = mu_head(h)                                   actions in [-1, 1] before clipping
//   value  = clamp(value_head(h), -kValueClip, kValueClip) * value_std + value_mean
// reproduces PolicyInference::act. A GRU policy (rnn_units H > 0, nets/actor_critic.h) first
// updates its state from x and the previous state h (PyTorch's GRU cell, gates r, z, n):
//   r = sigmoid(gru_x[0](x) + gru_h[0](h)),  z = sigmoid(gru_x[1](x) + gru_h[1](h))
//   n = tanh(gru_x[2](x) + r * gru_h[2](h)),  h' = n + z * (h - n)
// and its trunk reads [ x | h' ] (77 + H).

#include <array>
#include <cstdint>
#include <vector>

#include "nets/folded_encoder.h"

namespace navrl::nets {

struct PolicyWeights {
  static constexpr float kValueClip = 5.0f;  // PolicyNetImpl::kValueClip

  int rnn_units = 0;                  // H (0: the MLP policy)
  std::array<FoldedLinear, 3> gru_x;  // GRU gates r, z, n on x: 77 -> H each
  std::array<FoldedLinear, 3> gru_h;  // ... on h: H -> H each
  std::array<FoldedLinear, 3> trunk;  // 77 (+ H) -> 256 -> 128 -> 64
  FoldedLinear mu_head;               // 64 -> 3
  FoldedLinear value_head;            // 64 -> 1
  std::array<float, kActionDim> log_std{};
  float obs_raw_clip = 0, obs_clip = 0;
  std::vector<float> obs_mean, obs_std;  // [kStateDim]
  float value_mean = 0, value_std = 1;
};

// From a POLICY blob of any policy architecture (MLP or GRU); throws BlobError (nets/
// net_blob.h) for a blob that is not a policy.
PolicyWeights read_policy_weights(const std::vector<std::uint8_t>& blob);

}  // namespace navrl::nets
