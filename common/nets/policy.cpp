#include "nets/policy.h"

#include <cmath>

namespace navrl::nets {

PolicyNetImpl::PolicyNetImpl(double initial_log_std) {
  net = register_module("net", ActorCritic(initial_log_std));
  obs_mean = register_buffer("obs_mean", torch::zeros({kStateDim}));
  obs_std = register_buffer("obs_std", torch::ones({kStateDim}));
  obs_clip = register_buffer("obs_clip", torch::full({1}, 5.0));
  value_mean = register_buffer("value_mean", torch::zeros({1}));
  value_std = register_buffer("value_std", torch::ones({1}));
}

torch::Tensor PolicyNetImpl::normalize(const torch::Tensor& obs) const {
  const double clip = obs_clip.item<double>();
  const torch::Tensor state = obs.narrow(1, 0, kStateDim);
  const torch::Tensor latent =
      obs.narrow(1, kStateDim, obs.size(1) - kStateDim);
  return torch::cat({((state - obs_mean) / obs_std).clamp(-clip, clip), latent}, 1);
}

PolicyOutput PolicyNetImpl::forward(const torch::Tensor& obs) {
  return net->forward(normalize(obs));
}

torch::Tensor PolicyNetImpl::denormalize_value(const torch::Tensor& v) const {
  return v * value_std + value_mean;
}

torch::Tensor PolicyNetImpl::normalize_value(const torch::Tensor& v) const {
  return (v - value_mean) / value_std;
}

torch::Tensor gaussian_kl(const torch::Tensor& p_mu, const torch::Tensor& p_log_std,
                          const torch::Tensor& q_mu, const torch::Tensor& q_log_std) {
  // KL(N(mp,sp) || N(mq,sq)) = log(sq/sp) + (sp^2 + (mp-mq)^2) / (2 sq^2) - 1/2 per dim.
  const torch::Tensor p_var = torch::exp(2.0 * p_log_std);
  const torch::Tensor q_var = torch::exp(2.0 * q_log_std);
  const torch::Tensor kl =
      (q_log_std - p_log_std) + (p_var + (p_mu - q_mu).pow(2)) / (2.0 * q_var) - 0.5;
  return kl.sum(-1).mean();
}

torch::Tensor gaussian_entropy(const torch::Tensor& log_std) {
  return (0.5 + 0.5 * std::log(2.0 * M_PI) + log_std).sum(-1);
}

}  // namespace navrl::nets
