#pragma once
// The policy's weights in inference form (torch-free), for exports: the actor-critic's
// linear layers and the normaliser statistics of a POLICY blob (nets/policy.h), so that
//   s      = clamp(state, -obs_raw_clip, obs_raw_clip)
//   x      = [ clamp((s - obs_mean) / obs_std, -obs_clip, obs_clip) | latent ]
//   h      = ELU(trunk[2](ELU(trunk[1](ELU(trunk[0](x))))))          (ELU alpha 1)
//   mean   = mu_head(h)                                   actions in [-1, 1] before clipping
//   value  = clamp(value_head(h), -kValueClip, kValueClip) * value_std + value_mean
// reproduces PolicyInference::act.

#include <array>
#include <cstdint>
#include <vector>

#include "nets/folded_encoder.h"

namespace navrl::nets {

struct PolicyWeights {
  static constexpr float kValueClip = 5.0f;  // PolicyNetImpl::kValueClip

  std::array<FoldedLinear, 3> trunk;  // 77 -> 256 -> 128 -> 64
  FoldedLinear mu_head;               // 64 -> 3
  FoldedLinear value_head;            // 64 -> 1
  std::array<float, kActionDim> log_std{};
  float obs_raw_clip = 0, obs_clip = 0;
  std::vector<float> obs_mean, obs_std;  // [kStateDim]
  float value_mean = 0, value_std = 1;
};

// From a POLICY blob; throws BlobError (nets/net_blob.h) for a blob of another architecture.
PolicyWeights read_policy_weights(const std::vector<std::uint8_t>& blob);

}  // namespace navrl::nets
