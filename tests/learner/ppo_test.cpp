// GAE, the PPO loss terms, the KL-adaptive learning rate and the trainer's checkpoint, on
// hand-made numbers whose expected values are derived in the comments.
#include "learner/ppo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "learner/ppo_loss.h"
#include "nets/net_blob.h"
#include "nets/policy.h"
#include "nets/policy_inference.h"

namespace navrl::learner {
namespace {

TEST(Gae, HandComputedTrajectoryWithTimeoutAndCollision) {
  // T = 4, B = 2, gamma 0.9, lambda 0.5, rewards 1 everywhere, last_value 10.
  // Env 0: V = 1 2 3 4, timeout (truncated) at t=1, collision (terminated) at t=3.
  //   t=3 terminated: delta = 1 - 4 = -3 (no bootstrap)                  A = -3,    R = 1
  //   t=2: delta = 1 + 0.9*4 - 3 = 1.6; A = 1.6 + 0.45*(-3) = 0.25         R = 3.25
  //   t=1 timeout: r' = 1 + 0.9*V(o_1) = 2.8 (bootstrapped), no crossing:
  //        delta = 2.8 - 2 = 0.8                                         A = 0.8,   R = 2.8
  //   t=0: delta = 1 + 0.9*2 - 1 = 1.8; A = 1.8 + 0.45*0.8 = 2.16          R = 3.16
  // Env 1: V = 0, no ends: delta_3 = 1 + 0.9*10 = 10, then delta = 1:
  //   A3 = 10, A2 = 1 + 0.45*10 = 5.5, A1 = 1 + 0.45*5.5 = 3.475, A0 = 1 + 0.45*3.475 = 2.56375
  const float value[8] = {1, 0, 2, 0, 3, 0, 4, 0};  // [t][b]
  const float reward[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  const std::uint8_t terminated[8] = {0, 0, 0, 0, 0, 0, 1, 0};
  const std::uint8_t truncated[8] = {0, 0, 1, 0, 0, 0, 0, 0};
  const float last_value[2] = {10, 10};
  float adv[8], ret[8];
  compute_gae(4, 2, value, reward, terminated, truncated, last_value, 0.9, 0.5, adv, ret);
  const float want_adv[8] = {2.16f, 2.56375f, 0.8f, 3.475f, 0.25f, 5.5f, -3.f, 10.f};
  const float want_ret[8] = {3.16f, 2.56375f, 2.8f, 3.475f, 3.25f, 5.5f, 1.f, 10.f};
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(adv[i], want_adv[i], 1e-5) << "advantage " << i;
    EXPECT_NEAR(ret[i], want_ret[i], 1e-5) << "return " << i;
  }
}

TEST(PpoLoss, HandMadeTensors) {
  PpoConfig cfg;  // clip 0.2, critic_coef 2, bounds 1e-4 beyond 1.1, entropy 0
  // ratios exp(new - old) = 0.5 and 2, advantages 1:
  //   s0: max(-0.5, -clip(0.5)=-0.8) = -0.5;  s1: max(-2, -1.2) = -1.2  -> actor = -0.85
  const torch::Tensor log_prob = torch::zeros({2});
  const torch::Tensor old_log_prob = torch::tensor({std::log(2.0f), std::log(0.5f)});
  const torch::Tensor adv = torch::ones({2});
  // values 1, 0; old 0.5, 0; returns 2, 1:
  //   s0: max((1-2)^2, (0.5+0.2-2)^2 = 1.69) = 1.69;  s1: max(1, (0-1)^2) = 1 -> 1.345
  const torch::Tensor value = torch::tensor({1.0f, 0.0f});
  const torch::Tensor old_value = torch::tensor({0.5f, 0.0f});
  const torch::Tensor returns = torch::tensor({2.0f, 1.0f});
  // mu (1.5, 0, -2): 0.4^2 + 0.9^2 = 0.97; mu (0.5, 0.5, 0.5): 0 -> bounds 0.485
  const torch::Tensor mu = torch::tensor({1.5f, 0.0f, -2.0f, 0.5f, 0.5f, 0.5f}).view({2, 3});
  const torch::Tensor log_std = torch::zeros({3});
  const PpoLossTerms t =
      ppo_loss(log_prob, old_log_prob, adv, value, old_value, returns, mu, log_std, cfg);
  EXPECT_NEAR(t.actor.item<double>(), -0.85, 1e-6);
  EXPECT_NEAR(t.critic.item<double>(), 1.345, 1e-6);
  EXPECT_NEAR(t.bounds.item<double>(), 0.485, 1e-6);
  // Entropy of a unit Gaussian: 3 * (0.5 + 0.5 ln 2 pi) = 4.2568155.
  EXPECT_NEAR(t.entropy.item<double>(), 4.2568155, 1e-5);
  EXPECT_NEAR(t.clip_fraction.item<double>(), 1.0, 1e-6);
  // total = -0.85 + 0.5 * 2 * 1.345 + 1e-4 * 0.485
  EXPECT_NEAR(t.total.item<double>(), -0.85 + 1.345 + 0.0000485, 1e-6);

  cfg.clip_value = false;  // plain (v - R)^2: (1 + 1) / 2
  EXPECT_NEAR(ppo_loss(log_prob, old_log_prob, adv, value, old_value, returns, mu, log_std, cfg)
                  .critic.item<double>(),
              1.0, 1e-6);
}

TEST(PpoLoss, GaussianKl) {
  const torch::Tensor mu = torch::zeros({1, 3}), ls = torch::zeros({1, 3});
  EXPECT_NEAR(nets::gaussian_kl(mu, ls, mu, ls).item<double>(), 0.0, 1e-7);
  // Means 1 apart, unit sigmas: (0 + (1 + 1) / 2 - 0.5) = 0.5 per dim -> 1.5.
  EXPECT_NEAR(nets::gaussian_kl(mu + 1, ls, mu, ls).item<double>(), 1.5, 1e-6);
  // KL(p || q) with p: sigma e, q: sigma 1, same mean: log(1/e) + e^2 / 2 - 0.5 per dim.
  const double per_dim = -1.0 + std::exp(2.0) / 2.0 - 0.5;
  EXPECT_NEAR(nets::gaussian_kl(mu, ls + 1, mu, ls).item<double>(), 3 * per_dim, 1e-6);
}

TEST(AdaptiveLr, RlGamesRule) {
  PpoConfig cfg;  // threshold 0.016, bounds [1e-6, 1e-2]
  EXPECT_DOUBLE_EQ(adaptive_lr(1e-3, 0.05, cfg), 1e-3 / 1.5);   // > 2 x threshold
  EXPECT_DOUBLE_EQ(adaptive_lr(1e-3, 0.005, cfg), 1e-3 * 1.5);  // < threshold / 2
  EXPECT_DOUBLE_EQ(adaptive_lr(1e-3, 0.016, cfg), 1e-3);        // in the band
  EXPECT_DOUBLE_EQ(adaptive_lr(1e-3, 0.032, cfg), 1e-3);        // band edges stay
  EXPECT_DOUBLE_EQ(adaptive_lr(1e-3, 0.008, cfg), 1e-3);
  EXPECT_DOUBLE_EQ(adaptive_lr(1.2e-6, 1.0, cfg), 1e-6);  // bounded below
  EXPECT_DOUBLE_EQ(adaptive_lr(9e-3, 0.0, cfg), 1e-2);    // bounded above
}

PpoBatch synthetic_batch(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.f, 1.f);
  PpoBatch b;
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 77; ++k) b.obs.push_back(k < 13 ? 3.f * g(rng) + 1.f : g(rng));
    for (int k = 0; k < 3; ++k) {
      b.action.push_back(g(rng));
      b.old_mu.push_back(0.f);
      b.old_log_std.push_back(0.f);
    }
    b.old_log_prob.push_back(-2.f);
    b.old_value.push_back(g(rng));
    b.advantage.push_back(g(rng));
    b.returns.push_back(5.f + g(rng));
  }
  return b;
}

std::vector<float> act(const std::vector<std::uint8_t>& blob, const std::vector<float>& obs) {
  nets::PolicyInference p(blob);
  const int n = static_cast<int>(obs.size() / 77);
  std::vector<float> out(static_cast<std::size_t>(n) * 4);
  p.act(obs.data(), n, out.data(), out.data() + 3 * n);
  return out;
}

TEST(PpoTrainer, SameSeedSameBatchesSamePolicy) {
  PpoConfig cfg;
  cfg.minibatch = 64;
  cfg.mini_epochs = 2;
  PpoTrainer a(cfg, 7), b(cfg, 7);
  for (std::uint64_t it = 0; it < 2; ++it) {
    const PpoBatch batch = synthetic_batch(256, it);
    const PpoStats sa = a.update(batch), sb = b.update(batch);
    EXPECT_EQ(sa.kl, sb.kl);
    EXPECT_EQ(sa.actor_loss, sb.actor_loss);
    EXPECT_EQ(sa.minibatches, 8);
  }
  const PpoBatch probe = synthetic_batch(16, 99);
  EXPECT_EQ(act(a.policy_blob(), probe.obs), act(b.policy_blob(), probe.obs));
}

TEST(PpoTrainer, CheckpointResumesBitExactly) {
  PpoConfig cfg;
  cfg.minibatch = 64;
  cfg.mini_epochs = 2;
  PpoTrainer a(cfg, 3);
  a.update(synthetic_batch(256, 1));
  PpoTrainer b(cfg, 12345);  // different init: everything must come from the checkpoint
  b.restore(a.checkpoint());
  EXPECT_EQ(b.lr(), a.lr());
  const PpoBatch next = synthetic_batch(256, 2);
  const PpoStats sa = a.update(next), sb = b.update(next);
  EXPECT_EQ(sa.actor_loss, sb.actor_loss);
  EXPECT_EQ(sa.lr, sb.lr);
  const PpoBatch probe = synthetic_batch(16, 99);
  EXPECT_EQ(act(a.policy_blob(), probe.obs), act(b.policy_blob(), probe.obs));
}

TEST(PpoTrainer, NormaliserStatisticsTravelWithThePolicy) {
  PpoConfig cfg;
  PpoTrainer t(cfg, 1);
  const PpoBatch batch = synthetic_batch(512, 5);
  t.update(batch);
  nets::PolicyNet net;
  nets::load_module(*net, nets::kPolicyArchitecture, t.policy_blob());
  // State dims were drawn with mean 1, std 3; the value normaliser saw the old values
  // ~ N(0, 1) and the returns ~ N(5, 1): mean 2.5, std sqrt(1 + 2.5^2) = 2.69.
  for (int i = 0; i < 13; ++i) {
    EXPECT_NEAR(net->obs_mean[i].item<double>(), 1.0, 0.5);
    EXPECT_NEAR(net->obs_std[i].item<double>(), 3.0, 0.4);
  }
  EXPECT_NEAR(net->value_mean[0].item<double>(), 2.5, 0.2);
  EXPECT_NEAR(net->value_std[0].item<double>(), 2.69, 0.2);
}

TEST(PpoTrainer, CorruptCheckpointIsRefused) {
  PpoTrainer t(PpoConfig{}, 1);
  std::vector<std::uint8_t> ck = t.checkpoint();
  ck[ck.size() / 2] ^= 0x5A;
  EXPECT_THROW(t.restore(ck), std::exception);
  ck.resize(10);
  EXPECT_THROW(t.restore(ck), std::exception);
}

}  // namespace
}  // namespace navrl::learner
