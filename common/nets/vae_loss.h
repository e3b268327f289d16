#pragma once
// The VAE loss family of thesis §5.2.1 and §8.1, selectable so the six variants of table 8.1
// can be trained: {MSE, BCE} x {plain, depth-weighted, depth-weighted + edge}, plus KL.
// Per image, pixel terms are summed; the batch loss is their mean (thesis eq. 8.1).
// Includes <torch/torch.h>.

#include <torch/torch.h>

#include <string>

namespace navrl::nets {

struct VaeLossParams {
  std::string reconstruction = "bce";  // "mse" | "bce"
  bool depth_weighted = true;          // K_depth of eq. 5.11
  bool edge = true;                    // + K_edge * MAE on the edge mask
  double alpha_depth = 10.0;           // eq. 5.11
  double k_edge = 100.0;               // DESIGN.md §6
  double kl_weight = 1.0;
};

struct VaeLossTerms {
  torch::Tensor total;           // scalar, what is minimised
  torch::Tensor reconstruction;  // scalar, mean over the batch
  torch::Tensor edge;            // scalar (0 when off)
  torch::Tensor kl;              // scalar
};

// K_depth(d) = alpha * min(1 / (d + 0.5), 1), d the filtered target pixel (eq. 5.11).
torch::Tensor depth_gain(const torch::Tensor& target, double alpha);

// recon, target, mask: [N, 1, H, W] (mask may be undefined when edge is off); mu, log_var:
// [N, 64]. recon is the sigmoid output of the decoder, in (0, 1).
VaeLossTerms vae_loss(const torch::Tensor& recon, const torch::Tensor& target,
                      const torch::Tensor& mask, const torch::Tensor& mu,
                      const torch::Tensor& log_var, const VaeLossParams& params);

}  // namespace navrl::nets
