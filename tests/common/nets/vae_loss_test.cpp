#include "nets/vae_loss.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navrl::nets {
namespace {

VaeLossParams params(const std::string& rec, bool weighted, bool edge) {
  VaeLossParams p;
  p.reconstruction = rec;
  p.depth_weighted = weighted;
  p.edge = edge;
  return p;
}

// One 2x2 image: recon 0.5 everywhere, target 0.25; mu = 0, log var = 0 (KL = 0).
struct Fixture {
  torch::Tensor recon = torch::full({1, 1, 2, 2}, 0.5);
  torch::Tensor target = torch::full({1, 1, 2, 2}, 0.25);
  torch::Tensor mask = torch::tensor({1.0, 0.0, 0.0, 0.0}).view({1, 1, 2, 2});
  torch::Tensor mu = torch::zeros({1, 64});
  torch::Tensor log_var = torch::zeros({1, 64});
};

TEST(VaeLoss, MseSumsSquaredErrors) {
  // 4 pixels x (0.5 - 0.25)^2 = 4 x 0.0625 = 0.25.
  Fixture f;
  const auto t = vae_loss(f.recon, f.target, {}, f.mu, f.log_var, params("mse", false, false));
  EXPECT_NEAR(t.reconstruction.item<double>(), 0.25, 1e-6);
  EXPECT_NEAR(t.kl.item<double>(), 0.0, 1e-9);
  EXPECT_NEAR(t.total.item<double>(), 0.25, 1e-6);
}

TEST(VaeLoss, BceOfHalfAgainstQuarter) {
  // -(0.25 log 0.5 + 0.75 log 0.5) = log 2 per pixel; 4 log 2 = 2.7725887.
  Fixture f;
  const auto t = vae_loss(f.recon, f.target, {}, f.mu, f.log_var, params("bce", false, false));
  EXPECT_NEAR(t.reconstruction.item<double>(), 4 * std::log(2.0), 1e-5);
}

TEST(VaeLoss, DepthGainFollowsEquation511) {
  // K(0.25) = 10 min(1/0.75, 1) = 10; K(1) = 10/1.5 = 6.6667; K(0) = 10.
  const auto k = depth_gain(torch::tensor({0.25, 1.0, 0.0}), 10.0);
  EXPECT_NEAR(k[0].item<double>(), 10.0, 1e-6);
  EXPECT_NEAR(k[1].item<double>(), 10.0 / 1.5, 1e-5);
  EXPECT_NEAR(k[2].item<double>(), 10.0, 1e-6);
  // Weighted MSE: 0.25 x K(0.25) = 2.5.
  Fixture f;
  const auto t = vae_loss(f.recon, f.target, {}, f.mu, f.log_var, params("mse", true, false));
  EXPECT_NEAR(t.reconstruction.item<double>(), 2.5, 1e-5);
}

TEST(VaeLoss, EdgeTermIsKEdgeTimesMaskedMae) {
  // One masked pixel with |0.5 - 0.25| = 0.25: 100 x 0.25 = 25; plus the weighted MSE 2.5.
  Fixture f;
  const auto t = vae_loss(f.recon, f.target, f.mask, f.mu, f.log_var, params("mse", true, true));
  EXPECT_NEAR(t.edge.item<double>(), 25.0, 1e-4);
  EXPECT_NEAR(t.total.item<double>(), 27.5, 1e-4);
}

TEST(VaeLoss, KlOfUnitMeanIsHalfPerDimension) {
  // mu = 1, log var = 0: -1/2 (1 + 0 - 1 - 1) = 1/2 per dim, 64 dims = 32; two images, mean.
  Fixture f;
  const auto t = vae_loss(f.recon.repeat({2, 1, 1, 1}), f.target.repeat({2, 1, 1, 1}), {},
                          torch::ones({2, 64}), torch::zeros({2, 64}), params("mse", false, false));
  EXPECT_NEAR(t.kl.item<double>(), 32.0, 1e-5);
  EXPECT_NEAR(t.reconstruction.item<double>(), 0.25, 1e-6);  // per image, not per batch
}

TEST(VaeLoss, UnknownReconstructionIsRejected) {
  Fixture f;
  EXPECT_THROW(vae_loss(f.recon, f.target, {}, f.mu, f.log_var, params("l1", false, false)),
               std::invalid_argument);
}

}  // namespace
}  // namespace navrl::nets
