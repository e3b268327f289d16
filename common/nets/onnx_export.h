#pragma once
// navrl's networks as ONNX models (nets/onnx_graph.h), for running a trained policy outside
// navrl (README, "Using a trained policy elsewhere"). Torch-free.
//
// encoder.onnx   input  "depth"  [N, 1, H, W] normalised depth (sim/task.h: z-depth along
//                                the camera's optical axis / max range, 1 = no return)
//                output "mu"     [N, 64] the VAE's latent mean, what the policy observes
//                The folded form of nets/folded_encoder.h: eval-mode BatchNorms folded into
//                the convolutions they follow, bn1 of each block as a BatchNormalization with
//                mean 0, variance 1, epsilon 0 (an exact per-channel affine).
// policy.onnx    inputs "state"  [N, 13] raw state (sim/task.h build_state_observation)
//                       "latent" [N, 64] the encoder's mu
//                outputs "action_mean" [N, 3] the policy mean (deterministic action), to be
//                                clipped to [-1, 1] and scaled (sim/task.h scale_action)
//                        "value" [N, 1] the critic's return estimate (denormalised)
//                The normalisers are folded in (nets/policy_weights.h): Clip, Sub, Div, Clip.
//                A GRU policy adds input "hidden" [N, H] and output "hidden_out" [N, H]: the
//                caller feeds each step's hidden_out back as the next step's hidden, with
//                zeros at an episode's start.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "nets/folded_encoder.h"
#include "nets/policy_weights.h"

namespace navrl::nets {

// `metadata` is stored in the model's metadata_props (e.g. source checkpoint, architecture).
std::vector<std::uint8_t> encoder_onnx(const FoldedEncoder& encoder,
                                       const std::map<std::string, std::string>& metadata = {});
std::vector<std::uint8_t> policy_onnx(const PolicyWeights& policy,
                                      const std::map<std::string, std::string>& metadata = {});

}  // namespace navrl::nets
