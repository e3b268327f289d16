#include "nets/actor_critic.h"

#include <cmath>

namespace navrl::nets {

namespace nn = torch::nn;

ActorCriticImpl::ActorCriticImpl(double initial_log_std) {
  trunk = register_module(
      "trunk", nn::Sequential(nn::Linear(kObsDim, 256), nn::ELU(), nn::Linear(256, 128), nn::ELU(),
                              nn::Linear(128, 64), nn::ELU()));
  mu_head = register_module("mu_head", nn::Linear(64, kActionDim));
  value_head = register_module("value_head", nn::Linear(64, 1));
  log_std = register_parameter("log_std", torch::full({kActionDim}, initial_log_std));
}

PolicyOutput ActorCriticImpl::forward(const torch::Tensor& obs) {
  const torch::Tensor features = trunk->forward(obs);
  return PolicyOutput{mu_head(features), log_std, value_head(features)};
}

torch::Tensor gaussian_log_prob(const torch::Tensor& mean, const torch::Tensor& log_std,
                                const torch::Tensor& action) {
  // log N(a; m, s) = -((a - m)^2 / (2 s^2)) - log s - log(2 pi) / 2, per dimension.
  const torch::Tensor var = torch::exp(2.0 * log_std);
  const torch::Tensor per_dim =
      -(action - mean).pow(2) / (2.0 * var) - log_std - 0.5 * std::log(2.0 * M_PI);
  return per_dim.sum(-1);
}

}  // namespace navrl::nets
