#include "nets/policy.h"

#include <cmath>

namespace navrl::nets {

PolicyNetImpl::PolicyNetImpl(double initial_log_std, int rnn_units) {
  net = register_module("net", ActorCritic(initial_log_std, rnn_units));
  obs_raw_clip = register_buffer("obs_raw_clip", torch::full({1}, 5.0));
  obs_mean = register_buffer("obs_mean", torch::zeros({kStateDim}));
  obs_std = register_buffer("obs_std", torch::ones({kStateDim}));
  obs_clip = register_buffer("obs_clip", torch::full({1}, 5.0));
  value_mean = register_buffer("value_mean", torch::zeros({1}));
  value_std = register_buffer("value_std", torch::ones({1}));
}

torch::Tensor PolicyNetImpl::normalize(const torch::Tensor& obs) const {
  const double clip = obs_clip.item<double>(), raw = obs_raw_clip.item<double>();
  const torch::Tensor state = obs.narrow(1, 0, kStateDim).clamp(-raw, raw);
  const torch::Tensor latent = obs.narrow(1, kStateDim, obs.size(1) - kStateDim);
  return torch::cat({((state - obs_mean) / obs_std).clamp(-clip, clip), latent}, 1);
}

PolicyOutput PolicyNetImpl::forward(const torch::Tensor& obs) {
  return net->forward(normalize(obs));
}

PolicyOutput PolicyNetImpl::step(const torch::Tensor& obs, const torch::Tensor& h,
                                 torch::Tensor* h_out) {
  return net->step(normalize(obs), h, h_out);
}

PolicyOutput PolicyNetImpl::sequence(const torch::Tensor& obs, const torch::Tensor& h0,
                                     const torch::Tensor& reset) {
  return net->sequence(normalize(obs), h0, reset);
}

torch::Tensor PolicyNetImpl::denormalize_value(const torch::Tensor& v) const {
  return v.clamp(-kValueClip, kValueClip) * value_std + value_mean;
}

torch::Tensor PolicyNetImpl::normalize_value(const torch::Tensor& v) const {
  return ((v - value_mean) / value_std).clamp(-kValueClip, kValueClip);
}

torch::Tensor gaussian_kl(const torch::Tensor& p_mu, const torch::Tensor& p_sigma,
                          const torch::Tensor& q_mu, const torch::Tensor& q_sigma, double guard) {
  const torch::Tensor c1 = torch::log(q_sigma / p_sigma + guard);
  const torch::Tensor c2 =
      (p_sigma.pow(2) + (q_mu - p_mu).pow(2)) / (2.0 * (q_sigma.pow(2) + guard));
  return (c1 + c2 - 0.5).sum(-1).mean();
}

torch::Tensor gaussian_entropy(const torch::Tensor& log_std) {
  return (0.5 + 0.5 * std::log(2.0 * M_PI) + log_std).sum(-1);
}

}  // namespace navrl::nets
