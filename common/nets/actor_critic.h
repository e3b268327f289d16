#pragma once
// The actor-critic of thesis §5.1.3 (figure 5.3), libtorch: a shared MLP 77 -> 256 -> 128 ->
// 64 with ELU, a Gaussian policy head (linear mean, state-independent log sigma parameter)
// and a linear value head. Actions are clipped to [-1, 1] by the env, not by the network.
// Includes <torch/torch.h>: keep it out of widely included headers.

#include <torch/torch.h>

#include <string>

#include "sim/observation_layout.h"

namespace navrl::nets {

struct PolicyOutput {
  torch::Tensor mean;     // [N, 3]
  torch::Tensor log_std;  // [3]
  torch::Tensor value;    // [N, 1]
};

struct ActorCriticImpl : torch::nn::Module {
  explicit ActorCriticImpl(double initial_log_std = 0.0);
  // obs: [N, 77], already normalised by the learner's statistics.
  PolicyOutput forward(const torch::Tensor& obs);
  std::string architecture() const { return "actor_critic/77-256-128-64-3"; }

  torch::nn::Sequential trunk{nullptr};
  torch::nn::Linear mu_head{nullptr}, value_head{nullptr};
  torch::Tensor log_std;
};
TORCH_MODULE(ActorCritic);

// Log density of `action` under N(mean, exp(log_std)^2), summed over the action dims: [N].
torch::Tensor gaussian_log_prob(const torch::Tensor& mean, const torch::Tensor& log_std,
                                const torch::Tensor& action);

}  // namespace navrl::nets
