#pragma once
// The PPO loss terms on tensors (rl_games a2c_continuous), separate from the trainer so
// tests can check them on hand-made values. Includes <torch/torch.h>.

#include <torch/torch.h>

#include "config/config.h"

namespace navrl::learner {

struct PpoLossTerms {
  torch::Tensor actor;    // mean of max(-A r, -A clip(r, 1-eps, 1+eps)), r = pi_new / pi_old
  torch::Tensor critic;   // mean of max((v - R)^2, (v_old + clip(v - v_old, +-eps) - R)^2)
  torch::Tensor bounds;   // mean over rows of sum_dims relu(mu - b)^2 + relu(-b - mu)^2
  torch::Tensor entropy;  // mean entropy
  torch::Tensor total;    // actor + 0.5 critic_coef critic - entropy_coef entropy
                          //   + bounds_coef bounds
  torch::Tensor clip_fraction;
};

// All value tensors in the normalised value space; shapes [N] except mu [N,3], log_std [3].
PpoLossTerms ppo_loss(const torch::Tensor& log_prob, const torch::Tensor& old_log_prob,
                      const torch::Tensor& advantage, const torch::Tensor& value,
                      const torch::Tensor& old_value, const torch::Tensor& returns,
                      const torch::Tensor& mu, const torch::Tensor& log_std, const PpoConfig& cfg);

}  // namespace navrl::learner
