#pragma once
// The policy as it travels (WeightsKind POLICY): the actor-critic plus the normaliser
// statistics it was trained with (DESIGN.md §7), so actor and learner normalise exactly
// alike, as rl_games' RunningMeanStd does inside the thesis' model (§6.3.2). Buffers:
// obs_raw_clip [1]: the raw state is clipped to +-obs_raw_clip first (Isaac Gym's
// clipObservations, 5); obs_mean/obs_std [13] normalise the state part of the observation
// (the 64 latent features pass through unnormalised), clipped to +-obs_clip [1] after;
// value_mean/value_std [1]: the value head predicts normalised values (identity when value
// normalisation is off), clipped to +-kValueClip before denormalising as rl_games does.
// Includes <torch/torch.h>: keep it out of widely included headers.

#include <torch/torch.h>

#include <string>

#include "nets/actor_critic.h"
#include "nets/policy_inference.h"
#include "sim/observation_layout.h"

namespace navrl::nets {

struct PolicyNetImpl : torch::nn::Module {
  // rnn_units > 0: the recurrent actor-critic (nets/actor_critic.h).
  explicit PolicyNetImpl(double initial_log_std = 0.0, int rnn_units = 0);
  // obs: [N, 77] raw (un-normalised) observations.
  torch::Tensor normalize(const torch::Tensor& obs) const;
  // Mean [N,3], log_std [3] and the normalised value [N,1] for raw observations (MLP).
  PolicyOutput forward(const torch::Tensor& obs);
  // Recurrent: one step (ActorCriticImpl::step) and BPTT over sequences
  // (ActorCriticImpl::sequence), on raw observations.
  PolicyOutput step(const torch::Tensor& obs, const torch::Tensor& h, torch::Tensor* h_out);
  PolicyOutput sequence(const torch::Tensor& obs, const torch::Tensor& h0,
                        const torch::Tensor& reset);
  int rnn_units() const { return net->rnn_units(); }
  // rl_games' RunningMeanStd for values: normalize clips the result, denormalize its input,
  // to +-kValueClip.
  torch::Tensor denormalize_value(const torch::Tensor& v) const;
  torch::Tensor normalize_value(const torch::Tensor& v) const;
  static constexpr double kValueClip = 5.0;
  std::string architecture() const { return policy_architecture(rnn_units()); }

  ActorCritic net{nullptr};
  torch::Tensor obs_raw_clip, obs_mean, obs_std, obs_clip, value_mean, value_std;
};
TORCH_MODULE(PolicyNet);

// Diagonal-Gaussian KL(p || q) as rl_games' policy_kl(p_mu, p_sigma, q_mu, q_sigma) computes
// it (its 1e-5 guards included): per dim log(sq/sp + 1e-5) + (sp^2 + (mq - mp)^2) /
// (2 (sq^2 + 1e-5)) - 1/2, summed over action dims, mean over the batch. PPO calls it with
// p = the policy now, q = the stored (previous) one: KL(new || old). guard 0: the exact KL
// (0 for equal policies, where the guards give a small sigma-dependent offset).
torch::Tensor gaussian_kl(const torch::Tensor& p_mu, const torch::Tensor& p_sigma,
                          const torch::Tensor& q_mu, const torch::Tensor& q_sigma,
                          double guard = 1e-5);
// Entropy of N(mu, exp(log_std)^2), summed over the action dims.
torch::Tensor gaussian_entropy(const torch::Tensor& log_std);

}  // namespace navrl::nets
