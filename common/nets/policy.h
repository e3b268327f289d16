#pragma once
// The policy as it travels (WeightsKind POLICY): the actor-critic plus the normaliser
// statistics it was trained with (DESIGN.md §7), so actor and learner normalise exactly
// alike. Buffers: obs_mean/obs_std [13] for the state part of the observation (the 64
// latent features pass through unnormalised), obs_clip [1], value_mean/value_std [1] (the
// value head predicts normalised values; identity when value normalisation is off).
// Includes <torch/torch.h>: keep it out of widely included headers.

#include <torch/torch.h>

#include <string>

#include "nets/actor_critic.h"
#include "nets/policy_inference.h"
#include "sim/observation_layout.h"

namespace navrl::nets {

struct PolicyNetImpl : torch::nn::Module {
  explicit PolicyNetImpl(double initial_log_std = 0.0);
  // obs: [N, 77] raw (un-normalised) observations.
  torch::Tensor normalize(const torch::Tensor& obs) const;
  // Mean [N,3], log_std [3] and the normalised value [N,1] for raw observations.
  PolicyOutput forward(const torch::Tensor& obs);
  torch::Tensor denormalize_value(const torch::Tensor& v) const;
  torch::Tensor normalize_value(const torch::Tensor& v) const;
  static std::string architecture() { return kPolicyArchitecture; }

  ActorCritic net{nullptr};
  torch::Tensor obs_mean, obs_std, obs_clip, value_mean, value_std;
};
TORCH_MODULE(PolicyNet);

// Diagonal-Gaussian KL(p || q), summed over action dims, mean over the batch. rl_games'
// policy_kl(mu, sigma, old_mu, old_sigma) is KL(new || old): p = the new policy.
torch::Tensor gaussian_kl(const torch::Tensor& p_mu, const torch::Tensor& p_log_std,
                          const torch::Tensor& q_mu, const torch::Tensor& q_log_std);
// Entropy of N(mu, exp(log_std)^2), summed over the action dims.
torch::Tensor gaussian_entropy(const torch::Tensor& log_std);

}  // namespace navrl::nets
