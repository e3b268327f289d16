#include "nets/vae_loss.h"

#include <stdexcept>

namespace navrl::nets {

torch::Tensor depth_gain(const torch::Tensor& target, double alpha) {
  return alpha * torch::clamp_max(1.0 / (target + 0.5), 1.0);
}

VaeLossTerms vae_loss(const torch::Tensor& recon, const torch::Tensor& target,
                      const torch::Tensor& mask, const torch::Tensor& mu,
                      const torch::Tensor& log_var, const VaeLossParams& p) {
  const std::int64_t n = recon.size(0);
  torch::Tensor pixel;
  if (p.reconstruction == "mse") {
    pixel = (recon - target).pow(2);
  } else if (p.reconstruction == "bce") {
    // Clamped like torch's binary_cross_entropy so log(0) never appears.
    const torch::Tensor r = recon.clamp(1e-7, 1.0 - 1e-7);
    pixel = -(target * torch::log(r) + (1.0 - target) * torch::log(1.0 - r));
  } else {
    throw std::invalid_argument("vae loss: reconstruction '" + p.reconstruction +
                                "' is not allowed; expected mse or bce");
  }
  if (p.depth_weighted) pixel = pixel * depth_gain(target, p.alpha_depth);
  VaeLossTerms t;
  t.reconstruction = pixel.sum() / n;
  if (p.edge) {
    if (!mask.defined()) throw std::invalid_argument("vae loss: the edge term needs a mask");
    t.edge = p.k_edge * (mask * (recon - target).abs()).sum() / n;
  } else {
    t.edge = torch::zeros({}, recon.options());
  }
  // KL(q(z|d) || N(0, I)) = -1/2 sum(1 + log s^2 - mu^2 - s^2), per image.
  t.kl = -0.5 * (1.0 + log_var - mu.pow(2) - log_var.exp()).sum() / n;
  t.total = t.reconstruction + t.edge + p.kl_weight * t.kl;
  return t;
}

}  // namespace navrl::nets
