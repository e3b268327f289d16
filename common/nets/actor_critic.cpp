#include "nets/actor_critic.h"

#include <cmath>

namespace navrl::nets {

namespace nn = torch::nn;

ActorCriticImpl::ActorCriticImpl(double initial_log_std, int rnn_units) : rnn_units_(rnn_units) {
  if (rnn_units_ > 0) gru = register_module("gru", nn::GRUCell(kObsDim, rnn_units_));
  trunk = register_module(
      "trunk", nn::Sequential(nn::Linear(kObsDim + rnn_units_, 256), nn::ELU(),
                              nn::Linear(256, 128), nn::ELU(), nn::Linear(128, 64), nn::ELU()));
  mu_head = register_module("mu_head", nn::Linear(64, kActionDim));
  value_head = register_module("value_head", nn::Linear(64, 1));
  log_std = register_parameter("log_std", torch::full({kActionDim}, initial_log_std));
}

PolicyOutput ActorCriticImpl::heads(const torch::Tensor& features) {
  const torch::Tensor f = trunk->forward(features);
  return PolicyOutput{mu_head(f), log_std, value_head(f)};
}

PolicyOutput ActorCriticImpl::forward(const torch::Tensor& obs) {
  TORCH_CHECK(rnn_units_ == 0, "a recurrent actor-critic needs its state: use step()");
  return heads(obs);
}

PolicyOutput ActorCriticImpl::step(const torch::Tensor& obs, const torch::Tensor& h,
                                   torch::Tensor* h_out) {
  TORCH_CHECK(rnn_units_ > 0, "step() is for recurrent actor-critics");
  *h_out = gru->forward(obs, h);
  return heads(torch::cat({obs, *h_out}, 1));
}

PolicyOutput ActorCriticImpl::sequence(const torch::Tensor& obs, const torch::Tensor& h0,
                                       const torch::Tensor& reset) {
  TORCH_CHECK(rnn_units_ > 0, "sequence() is for recurrent actor-critics");
  const std::int64_t S = h0.size(0), T = obs.size(0) / S;
  TORCH_CHECK(T * S == obs.size(0), "sequence(): ", obs.size(0), " rows are not T x ", S);
  const torch::Tensor keep = (1.0 - reset.to(obs.dtype())).view({T, S, 1});
  const torch::Tensor x = obs.view({T, S, obs.size(1)});
  std::vector<torch::Tensor> states;
  states.reserve(static_cast<std::size_t>(T));
  torch::Tensor h = h0;
  for (std::int64_t t = 0; t < T; ++t) {
    h = gru->forward(x[t], h * keep[t]);
    states.push_back(h);
  }
  // The MLP runs once over all T*S rows.
  return heads(torch::cat({obs, torch::cat(states, 0)}, 1));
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
