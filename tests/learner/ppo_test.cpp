// GAE, the PPO loss terms, the KL-adaptive learning rate and the trainer's checkpoint, on
// hand-made numbers whose expected values are derived in the comments; the recurrent
// policy: BPTT against finite differences, resets, warm start, and a memory task only a
// GRU can solve.
#include "learner/ppo.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include "learner/experience.h"
#include "learner/ppo_loss.h"
#include "messages/experience_layout.h"
#include "nets/net_blob.h"
#include "nets/policy.h"
#include "nets/policy_inference.h"
#include "support/ppo_batch.h"
#include "util/sections.h"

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

TEST(PpoLoss, GaussianKlAsRlGamesPolicyKl) {
  const torch::Tensor mu = torch::zeros({1, 3}), sigma = torch::ones({1, 3});
  // rl_games' guards make KL(p || p) = log(1 + 1e-5) + 1 / (2 (1 + 1e-5)) - 1/2
  // = 9.99995e-6 - 4.99995e-6 = 5.0e-6 per dim, 1.5e-5 over three.
  const double guard = std::log(1 + 1e-5) + 0.5 / (1 + 1e-5) - 0.5;
  EXPECT_NEAR(nets::gaussian_kl(mu, sigma, mu, sigma).item<double>(), 3 * guard, 1e-7);  // fp32
  // Means 1 apart, unit sigmas: log(1 + 1e-5) + (1 + 1) / (2 (1 + 1e-5)) - 1/2 per dim.
  const double shifted = std::log(1 + 1e-5) + 1.0 / (1 + 1e-5) - 0.5;
  EXPECT_NEAR(nets::gaussian_kl(mu + 1, sigma, mu, sigma).item<double>(), 3 * shifted, 1e-6);
  // p: sigma e, q: sigma 1, same mean: log(1/e + 1e-5) + e^2 / (2 (1 + 1e-5)) - 1/2.
  const double e = std::exp(1.0);
  const double wide = std::log(1 / e + 1e-5) + e * e / (2 * (1 + 1e-5)) - 0.5;
  EXPECT_NEAR(nets::gaussian_kl(mu, sigma * e, mu, sigma).item<double>(), 3 * wide, 1e-5);
}

TEST(ValueNormaliser, ValuesThenReturnsEachWithTheStatisticsAfterTheirOwnUpdate) {
  // rl_games' prepare_dataset. Prior (n 1, m 0, v 1).
  // Values {1, 3}: mean 2, unbiased var 2 -> n 3, m 4/3, v 23/9 (running_stats_test).
  //   normalised: (1 - 4/3) / sqrt(23/9 + 1e-5) = -0.20851, (3 - 4/3) / ... = 1.04257
  // Returns {5, 7}: mean 6, unbiased var 2; d = 14/3, n' = 5, m' = 4/3 + (14/3)(2/5) = 48/15 = 3.2,
  //   v' = (23/9 * 3 + 2 * 2 + (196/9) * 3 * 2 / 5) / 5 = (23/3 + 4 + 392/15) / 5 = 7.56;
  //   normalised: (5 - 3.2) / sqrt(7.56 + 1e-5) = 0.65465, (7 - 3.2) / ... = 1.38205
  nets::RunningStats s(1);
  const std::vector<float> v = update_and_normalize(s, {1.f, 3.f}, 5.0);
  EXPECT_NEAR(v[0], (1 - 4.0 / 3) / std::sqrt(23.0 / 9 + 1e-5), 1e-6);
  EXPECT_NEAR(v[1], (3 - 4.0 / 3) / std::sqrt(23.0 / 9 + 1e-5), 1e-6);
  const std::vector<float> r = update_and_normalize(s, {5.f, 7.f}, 5.0);
  EXPECT_NEAR(s.var(0), 7.56, 1e-12);
  EXPECT_NEAR(r[0], (5 - 3.2) / std::sqrt(7.56 + 1e-5), 1e-6);
  EXPECT_NEAR(r[1], (7 - 3.2) / std::sqrt(7.56 + 1e-5), 1e-6);
  // A value far out is clipped to +-5 in normalised units: 1000 values of +-1, then a batch
  // of 999 zeros and one 100 (mean 0.05, sd about 2.45: 100 is ~41 sd out).
  nets::RunningStats wide(1);
  std::vector<float> pm(1000), out(1000, 0.f);
  for (std::size_t i = 0; i < pm.size(); ++i) pm[i] = i % 2 ? 1.f : -1.f;
  update_and_normalize(wide, pm, 5.0);
  out.back() = 100.f;
  EXPECT_FLOAT_EQ(update_and_normalize(wide, out, 5.0).back(), 5.0f);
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

// ppo.mirror_coef: mean over rows of |mu(M o) - M_a mu(o)|^2 of an MLP policy blob, the
// means clipped as the env clips them.
double asymmetry(const std::vector<std::uint8_t>& blob, const PpoBatch& b) {
  const std::vector<float> a = act(blob, b.obs), m = act(blob, b.obs_mirror);
  const std::size_t n = b.size();
  double sum = 0;
  for (std::size_t r = 0; r < n; ++r) {
    for (int k = 0; k < kActionDim; ++k) {
      // As the env flies them: clipped to [-1, 1].
      const auto clip = [](float v) { return std::clamp(v, -1.f, 1.f); };
      const double d =
          clip(m[r * kActionDim + k]) - kActionMirrorSign[k] * clip(a[r * kActionDim + k]);
      sum += d * d;
    }
  }
  return sum / static_cast<double>(n);
}

TEST(PpoTrainer, MirrorLossMakesThePolicyActMirroredOnMirroredObservations) {
  PpoConfig cfg;
  cfg.minibatch = 64;
  cfg.mini_epochs = 4;
  PpoTrainer off(cfg, 3);
  cfg.mirror_coef = 1.0;
  PpoTrainer on(cfg, 3);
  PpoBatch probe = synthetic_batch(256, 99);
  add_mirror_images(probe);
  const double before = asymmetry(on.policy_blob(), probe);
  double first = 0, last = 0;
  for (std::uint64_t it = 0; it < 12; ++it) {
    PpoBatch batch = synthetic_batch(256, it);
    add_mirror_images(batch);
    EXPECT_EQ(off.update(batch).mirror_loss, 0.0);  // off: not computed
    const double loss = on.update(batch).mirror_loss;
    (it == 0 ? first : last) = loss;
  }
  const double a_off = asymmetry(off.policy_blob(), probe),
               a_on = asymmetry(on.policy_blob(), probe);
  std::cout << "asymmetry on unseen rows: initial " << before << ", trained without the loss "
            << a_off << ", with it " << a_on << "; mirror_loss " << first << " -> " << last << "\n";
  // PPO on random advantages moves the policy (the loss's target) at random: without the loss
  // it grows 7x more asymmetric on unseen rows; the loss keeps it near its start.
  EXPECT_GT(first, 0.0);
  EXPECT_LT(a_on, 0.2 * a_off);
  // On, a batch without the mirror images is refused.
  EXPECT_THROW(on.update(synthetic_batch(64, 5)), std::invalid_argument);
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

// A trainer whose learning rate is 0: the policy stays the behaviour policy.
PpoConfig frozen() {
  PpoConfig cfg;
  cfg.lr = 0;
  cfg.lr_schedule = "fixed";
  cfg.minibatch = 64;
  cfg.mini_epochs = 3;
  return cfg;
}

TEST(PpoTrainer, KlAfterTheFirstPassIsAgainstThePreviousPass) {
  // The batch's behaviour policy (mu 0, sigma 1) differs from the network's. With lr 0
  // the network never moves: rl_games' refreshed reference makes every later pass compare
  // the policy with itself (only the guard terms remain, 1.5e-5), while the behaviour
  // reference keeps measuring the first pass's distance.
  PpoConfig cfg = frozen();
  const PpoBatch batch = synthetic_batch(256, 4);
  PpoTrainer rl_games(cfg, 7);
  const PpoStats a = rl_games.update(batch);
  const double guard = 3 * (std::log(1 + 1e-5) + 0.5 / (1 + 1e-5) - 0.5);
  EXPECT_GT(a.kl_first_epoch, 1e-3);
  EXPECT_NEAR(a.kl, guard, 1e-7);
  cfg.kl_reference = "behaviour";
  PpoTrainer behaviour(cfg, 7);
  const PpoStats b = behaviour.update(batch);
  EXPECT_DOUBLE_EQ(b.kl_first_epoch, a.kl_first_epoch);
  // Against the behaviour policy the last pass still measures the whole distance (not the
  // same number as the first pass: the state normaliser moved during that one).
  EXPECT_GT(b.kl, 0.5 * b.kl_first_epoch);
  EXPECT_GT(b.kl, 100 * a.kl);
}

TEST(PpoTrainer, BehaviourKlIsThePolicysDistanceBeforeTheUpdateSeesTheBatch) {
  // A batch acted by the trainer's own policy: kl_behaviour (the exact KL) is float
  // rounding, though the first pass' KL is not, since the state normaliser moves with this
  // batch's states (mean 1, sd 3) during that pass. After an update that moved the policy,
  // the same batch measures the move.
  PpoConfig cfg;
  cfg.minibatch = 64;
  cfg.mini_epochs = 2;
  PpoTrainer trainer(cfg, 5);
  PpoBatch batch = synthetic_batch(256, 6);
  const std::vector<float> out = act(trainer.policy_blob(), batch.obs);
  const std::size_t n = batch.size();
  std::copy(out.begin(), out.begin() + static_cast<long>(3 * n), batch.old_mu.begin());
  const double guard = 3 * (std::log(1 + 1e-5) + 0.5 / (1 + 1e-5) - 0.5);
  const PpoStats first = trainer.update(batch);
  EXPECT_NEAR(first.kl_behaviour, 0, 1e-7);
  EXPECT_GT(first.kl_first_epoch, guard + 1e-4);
  const PpoStats second = trainer.update(batch);
  EXPECT_GT(second.kl_behaviour, 1e-4);
}

TEST(PpoTrainer, ReportsEachActionsSigmaAndMeanAbsoluteMean) {
  // lr 0: the policy after the update is the one every pass evaluated, so the reported sigma
  // is exp(initial_log_std) and the mean |mu| is that of the policy's own means on the batch
  // (the normaliser stops moving after the first mini-epoch; the report is of the last).
  PpoConfig cfg = frozen();
  cfg.initial_log_std = -0.7;
  const PpoBatch batch = synthetic_batch(256, 5);
  PpoTrainer trainer(cfg, 7);
  const PpoStats s = trainer.update(batch);
  const std::vector<float> out = act(trainer.policy_blob(), batch.obs);
  const std::size_t n = batch.size();
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(s.sigma[d], std::exp(-0.7), 1e-6) << d;
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += std::abs(out[i * 3 + d]);
    EXPECT_GT(s.mean_abs_mu[d], 0.0) << d;
    EXPECT_NEAR(s.mean_abs_mu[d], sum / static_cast<double>(n), 1e-5) << d;
  }
}

TEST(PpoTrainer, StateStatisticsGrowMinibatchByMinibatchInTheFirstMiniEpochOnly) {
  // rl_games runs its input normaliser in train mode during the first mini-epoch: four
  // contiguous minibatches of 64 update it four times; the later mini-epochs do not, so
  // the result is the prior merged with the four minibatches in order, and the raw states
  // are clipped to +-5 before (thesis §6.3.2).
  PpoConfig cfg = frozen();
  const PpoBatch batch = synthetic_batch(256, 6);
  PpoTrainer t(cfg, 1);
  t.update(batch);
  nets::RunningStats expected(13);
  std::vector<float> clipped = batch.obs;
  for (std::size_t r = 0; r < 256; ++r) {
    for (int i = 0; i < 13; ++i) {
      float& x = clipped[r * 77 + static_cast<std::size_t>(i)];
      x = std::clamp(x, -5.f, 5.f);
    }
  }
  for (int k = 0; k < 4; ++k) expected.add(clipped.data() + k * 64 * 77, 64, 77);
  nets::PolicyNet net;
  nets::load_module(*net, nets::kPolicyArchitecture, t.policy_blob());
  for (int i = 0; i < 13; ++i) {
    EXPECT_NEAR(net->obs_mean[i].item<double>(), expected.mean(static_cast<std::size_t>(i)), 1e-6);
    EXPECT_NEAR(net->obs_std[i].item<double>(),
                std::sqrt(expected.var(static_cast<std::size_t>(i)) + 1e-5), 1e-5);
  }
  EXPECT_EQ(net->obs_raw_clip[0].item<double>(), 5.0);
}

TEST(PpoTrainer, NormaliserStatisticsTravelWithThePolicy) {
  PpoConfig cfg;
  cfg.obs_raw_clip = 1e6;  // the drawn states reach 1 +- 9: keep them unclipped here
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

// A policy blob's parameters, in PolicyNet::parameters() order, and its state normaliser.
std::vector<torch::Tensor> parameters_of(const std::vector<std::uint8_t>& blob) {
  nets::PolicyNet net;
  nets::load_module(*net, nets::kPolicyArchitecture, blob);
  std::vector<torch::Tensor> p;
  for (const torch::Tensor& t : net->parameters()) p.push_back(t.detach().clone());
  p.push_back(net->obs_mean.clone());
  return p;
}

TEST(PpoTrainer, AveragedWeightsFollowTheUpdatesByEmaDecayAndSurviveACheckpoint) {
  PpoConfig cfg;
  cfg.minibatch = 64;
  cfg.mini_epochs = 2;
  cfg.ema_decay = 0.75;
  PpoTrainer t(cfg, 5);
  EXPECT_EQ(t.averaged_policy_blob(), t.policy_blob());  // no update yet: the weights
  t.update(synthetic_batch(256, 1));
  EXPECT_EQ(t.averaged_policy_blob(), t.policy_blob());  // the average starts here
  const std::vector<torch::Tensor> w1 = parameters_of(t.policy_blob());
  t.update(synthetic_batch(256, 2));
  const std::vector<torch::Tensor> w2 = parameters_of(t.policy_blob());
  const std::vector<torch::Tensor> avg = parameters_of(t.averaged_policy_blob());
  ASSERT_EQ(avg.size(), w1.size());
  double moved = 0;
  for (std::size_t i = 0; i + 1 < avg.size(); ++i) {  // 0.75 w1 + 0.25 w2
    EXPECT_TRUE(torch::allclose(avg[i], 0.75 * w1[i] + 0.25 * w2[i], 1e-5, 1e-6)) << i;
    moved = std::max(moved, (w2[i] - w1[i]).abs().max().item<double>());
  }
  EXPECT_GT(moved, 1e-4);                            // the updates moved the weights
  EXPECT_TRUE(torch::equal(avg.back(), w2.back()));  // the normalisers are the current ones
  // The average travels in the checkpoint and goes on from there bit-exactly.
  PpoTrainer resumed(cfg, 99);
  resumed.restore(t.checkpoint());
  EXPECT_EQ(resumed.averaged_policy_blob(), t.averaged_policy_blob());
  const PpoBatch next = synthetic_batch(256, 3);
  t.update(next);
  resumed.update(next);
  EXPECT_EQ(resumed.averaged_policy_blob(), t.averaged_policy_blob());
  EXPECT_NE(t.averaged_policy_blob(), t.policy_blob());
}

TEST(PpoTrainer, WithoutAnAverageThePolicyIsTheTrainedWeights) {
  PpoConfig cfg;
  cfg.minibatch = 64;
  cfg.mini_epochs = 2;
  PpoTrainer off(cfg, 5);  // ema_decay 0
  off.update(synthetic_batch(256, 1));
  off.update(synthetic_batch(256, 2));
  EXPECT_EQ(off.averaged_policy_blob(), off.policy_blob());
  EXPECT_EQ(unpack_sections(off.checkpoint(), "test").count("average"), 0u);
  // A checkpoint without an average restarts it at the next update in a trainer that has one.
  cfg.ema_decay = 0.9;
  PpoTrainer on(cfg, 6);
  on.restore(off.checkpoint());
  EXPECT_EQ(on.averaged_policy_blob(), on.policy_blob());
  on.update(synthetic_batch(256, 3));
  EXPECT_EQ(on.averaged_policy_blob(), on.policy_blob());
}

TEST(PpoTrainer, CorruptCheckpointIsRefused) {
  PpoTrainer t(PpoConfig{}, 1);
  std::vector<std::uint8_t> ck = t.checkpoint();
  ck[ck.size() / 2] ^= 0x5A;
  EXPECT_THROW(t.restore(ck), std::exception);
  ck.resize(10);
  EXPECT_THROW(t.restore(ck), std::exception);
}

// ---- The recurrent policy (policy.recurrent: gru) ----

constexpr int kUnits = 6;

// S sequences of T rows in PpoBatch's recurrent layout, start states ~ N(0, 0.5^2) and a
// reset inside some sequences.
PpoBatch recurrent_batch(std::size_t S, int T, std::uint64_t seed) {
  PpoBatch b = synthetic_batch(S * static_cast<std::size_t>(T), seed);
  b.rnn_units = kUnits;
  b.seq_len = T;
  std::mt19937_64 rng(seed + 1000);
  std::normal_distribution<float> g(0.f, 0.5f);
  for (std::size_t i = 0; i < S * kUnits; ++i) b.rnn_h0.push_back(g(rng));
  for (std::size_t s = 0; s < S; ++s) {
    for (int t = 0; t < T; ++t)
      b.reset.push_back(t > 0 && (s + static_cast<std::size_t>(t)) % 5 == 0);
  }
  return b;
}

// The same rows as sequences of 8 with zero start states and no resets, for a GRU of kUnits
// whose state columns are zero: it sees exactly what an MLP sees in `rows`.
PpoBatch as_sequences(const PpoBatch& rows) {
  PpoBatch seq = rows;
  seq.rnn_units = kUnits;
  seq.seq_len = 8;
  seq.rnn_h0.assign(rows.size() / 8 * kUnits, 0.f);
  seq.reset.assign(rows.size(), 0);
  return seq;
}

TEST(RecurrentPolicy, ArchitectureNamesItsGruSize) {
  EXPECT_EQ(nets::policy_rnn_units(nets::kPolicyArchitecture), 0);
  EXPECT_EQ(nets::policy_rnn_units(nets::policy_architecture(64)), 64);
  EXPECT_EQ(nets::policy_architecture(0), nets::kPolicyArchitecture);
  EXPECT_EQ(nets::policy_rnn_units("policy/gru64-77+32-256-128-64-3/state-norm-13/v2"), -1);
  EXPECT_EQ(nets::policy_rnn_units("encoder/x"), -1);
  EXPECT_EQ(nets::PolicyNet(0.0, 8)->architecture(), nets::policy_architecture(8));
}

TEST(RecurrentPolicy, SequenceEqualsStepByStepWithResets) {
  torch::manual_seed(3);
  nets::PolicyNet net(0.0, kUnits);
  const int T = 6, S = 4;
  const torch::Tensor obs = torch::randn({T * S, kObsDim});
  const torch::Tensor h0 = torch::randn({S, kUnits});
  torch::Tensor reset = torch::zeros({T * S}, torch::kUInt8);
  reset[2 * S + 1] = 1;  // sequence 1 starts a new episode at t = 2
  reset[5 * S + 3] = 1;
  torch::NoGradGuard no_grad;
  const nets::PolicyOutput all = net->sequence(obs, h0, reset);
  torch::Tensor h = h0.clone();
  for (int t = 0; t < T; ++t) {
    const torch::Tensor keep = 1.0 - reset.slice(0, t * S, (t + 1) * S).to(torch::kFloat32);
    torch::Tensor next;
    const nets::PolicyOutput one =
        net->step(obs.slice(0, t * S, (t + 1) * S), h * keep.unsqueeze(1), &next);
    EXPECT_TRUE(torch::allclose(one.mean, all.mean.slice(0, t * S, (t + 1) * S), 1e-6, 1e-6))
        << "t=" << t;
    EXPECT_TRUE(torch::allclose(one.value, all.value.slice(0, t * S, (t + 1) * S), 1e-6, 1e-6));
    h = next;
  }
  // The state matters: another start state changes the first steps' actions.
  const nets::PolicyOutput other = net->sequence(obs, torch::zeros_like(h0), reset);
  EXPECT_GT((other.mean.slice(0, 0, S) - all.mean.slice(0, 0, S)).abs().max().item<double>(), 1e-4);
}

TEST(RecurrentPolicy, BpttGradientsMatchFiniteDifferences) {
  torch::manual_seed(5);
  nets::PolicyNet net(0.0, kUnits);
  net->to(torch::kFloat64);
  const int T = 5, S = 3;
  const auto f64 = torch::TensorOptions().dtype(torch::kFloat64);
  const torch::Tensor obs = torch::randn({T * S, kObsDim}, f64);
  torch::Tensor h0 = (0.5 * torch::randn({S, kUnits}, f64)).requires_grad_(true);
  torch::Tensor reset = torch::zeros({T * S}, torch::kUInt8);
  reset[3 * S + 1] = 1;
  const torch::Tensor w = torch::randn({T * S, kActionDim + 1}, f64);
  const auto loss = [&] {
    const nets::PolicyOutput out = net->sequence(obs, h0, reset);
    return (torch::cat({out.mean, out.value}, 1) * w).sum();
  };
  net->zero_grad();
  loss().backward();
  nets::ActorCriticImpl& ac = *net->net;
  const auto trunk0 = std::dynamic_pointer_cast<torch::nn::LinearImpl>(ac.trunk->ptr(0));
  const std::vector<std::pair<std::string, torch::Tensor>> checked = {
      {"gru.weight_hh", ac.gru->weight_hh}, {"gru.weight_ih", ac.gru->weight_ih},
      {"gru.bias_hh", ac.gru->bias_hh},     {"gru.bias_ih", ac.gru->bias_ih},
      {"trunk0.weight", trunk0->weight},    {"h0", h0}};
  std::mt19937_64 rng(11);
  const double eps = 1e-6;
  int compared = 0;
  for (const auto& [name, p] : checked) {
    const torch::Tensor grad = p.grad().reshape(-1);
    torch::NoGradGuard no_grad;
    torch::Tensor flat = p.view(-1);
    for (int k = 0; k < 6; ++k) {
      // trunk0: the GRU-state columns (77..) carry the gradient through time.
      std::int64_t i = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(flat.numel()));
      if (name == "trunk0.weight") i = (i / (kObsDim + kUnits)) * (kObsDim + kUnits) + kObsDim + k;
      const double x = flat[i].item<double>();
      flat[i] = x + eps;
      const double up = loss().item<double>();
      flat[i] = x - eps;
      const double down = loss().item<double>();
      flat[i] = x;
      const double numeric = (up - down) / (2 * eps);
      EXPECT_NEAR(grad[i].item<double>(), numeric, 1e-7 + 1e-6 * std::abs(numeric))
          << name << "[" << i << "]";
      ++compared;
    }
  }
  EXPECT_EQ(compared, 36);
  // A reset cuts BPTT: the loss of sequence 1 from t = 3 on has no gradient to its start
  // state or to its earlier observations.
  torch::Tensor obs_g = obs.clone().requires_grad_(true);
  torch::Tensor h0_g = h0.detach().clone().requires_grad_(true);
  const nets::PolicyOutput out = net->sequence(obs_g, h0_g, reset);
  torch::Tensor later = torch::zeros({T * S}, f64);
  for (int t = 3; t < T; ++t) later[t * S + 1] = 1;
  (out.mean.sum(1) * later).sum().backward();
  EXPECT_EQ(h0_g.grad()[1].abs().max().item<double>(), 0.0);
  for (int t = 0; t < 3; ++t) EXPECT_EQ(obs_g.grad()[t * S + 1].abs().max().item<double>(), 0.0);
  EXPECT_GT(obs_g.grad()[3 * S + 1].abs().max().item<double>(), 0.0);
  // Without the reset the start state does reach those steps.
  h0_g.grad().zero_();
  (net->sequence(obs_g, h0_g, torch::zeros_like(reset)).mean.sum(1) * later).sum().backward();
  EXPECT_GT(h0_g.grad()[1].abs().max().item<double>(), 0.0);
}

TEST(RecurrentPolicy, InferenceCarriesTheStateAndNeedsIt) {
  PpoTrainer t(PpoConfig{}, 2, kUnits);
  const std::vector<std::uint8_t> blob = t.policy_blob();
  EXPECT_EQ(nets::blob_architecture(blob), nets::policy_architecture(kUnits));
  nets::PolicyInference p(blob);
  ASSERT_EQ(p.rnn_units(), kUnits);
  const PpoBatch b = synthetic_batch(2, 8);
  std::vector<float> mean(6), value(2), hidden(2 * kUnits, 0.f);
  EXPECT_THROW(p.act(b.obs.data(), 2, mean.data(), value.data()), std::invalid_argument);
  // Two steps on the same observations: the second acts from the first's state.
  p.act(b.obs.data(), 2, mean.data(), value.data(), hidden.data());
  const std::vector<float> first = mean, h1 = hidden;
  EXPECT_NE(h1, std::vector<float>(2 * kUnits, 0.f));
  p.act(b.obs.data(), 2, mean.data(), value.data(), hidden.data());
  EXPECT_NE(mean, first);
  // The same from the network's sequence over the two steps.
  nets::PolicyNet net(0.0, kUnits);
  nets::load_module(*net, net->architecture(), blob);
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(b.obs.data()), {2, kObsDim});
  const nets::PolicyOutput seq = net->sequence(torch::cat({x, x}, 0), torch::zeros({2, kUnits}),
                                               torch::zeros({4}, torch::kUInt8));
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(seq.mean.reshape(-1)[i].item<float>(), first[static_cast<std::size_t>(i)], 1e-6);
    EXPECT_NEAR(seq.mean.reshape(-1)[6 + i].item<float>(), mean[static_cast<std::size_t>(i)], 1e-6);
  }
}

TEST(PpoTrainer, RecurrentSameSeedSameBatchesSamePolicyAndBitExactResume) {
  PpoConfig cfg;
  cfg.minibatch = 64;  // 8 sequences of 8
  cfg.mini_epochs = 2;
  PpoTrainer a(cfg, 7, kUnits), b(cfg, 7, kUnits);
  EXPECT_EQ(a.rnn_units(), kUnits);
  for (std::uint64_t it = 0; it < 2; ++it) {
    const PpoBatch batch = recurrent_batch(32, 8, it);
    const PpoStats sa = a.update(batch), sb = b.update(batch);
    EXPECT_EQ(sa.kl, sb.kl);
    EXPECT_EQ(sa.actor_loss, sb.actor_loss);
    EXPECT_EQ(sa.minibatches, 8);  // 32 sequences / 8 per minibatch x 2 epochs
  }
  PpoTrainer c(cfg, 999, kUnits);
  c.restore(a.checkpoint());
  const PpoBatch next = recurrent_batch(32, 8, 5);
  EXPECT_EQ(a.update(next).actor_loss, c.update(next).actor_loss);
  EXPECT_EQ(a.policy_blob(), c.policy_blob());
}

// The GRU's mirror loss (both sequences from a zero state) keeps the policy symmetric where
// a trainer that only measures it (a negligible weight) drifts.
TEST(PpoTrainer, RecurrentMirrorLossKeepsThePolicySymmetric) {
  PpoConfig cfg;
  cfg.minibatch = 64;
  cfg.mini_epochs = 4;
  cfg.mirror_coef = 1e-9;
  PpoTrainer measured(cfg, 3, kUnits);
  cfg.mirror_coef = 1.0;
  PpoTrainer on(cfg, 3, kUnits);
  double a_measured = 0, a_on = 0;
  for (std::uint64_t it = 0; it < 12; ++it) {
    PpoBatch batch = recurrent_batch(32, 8, it);
    add_mirror_images(batch);
    a_measured = measured.update(batch).mirror_loss;
    a_on = on.update(batch).mirror_loss;
  }
  EXPECT_GT(a_on, 0.0);
  EXPECT_LT(a_on, 0.5 * a_measured) << "mirror_loss " << a_on << " against " << a_measured;
}

// The mirror images replay from their own start states (the actor's policy state on them),
// not from the batch's or a zero state: the loss changes with them, and a batch without
// them is refused.
TEST(PpoTrainer, RecurrentMirrorLossReplaysTheMirrorImagesFromTheirStartStates) {
  PpoConfig cfg;
  cfg.minibatch = 64;
  cfg.mini_epochs = 1;
  cfg.mirror_coef = 1e-9;  // measured, no pull
  PpoBatch batch = recurrent_batch(16, 8, 5);
  add_mirror_images(batch);
  PpoTrainer same_start(cfg, 3, kUnits), zero_start(cfg, 3, kUnits);
  const double from_h = same_start.update(batch).mirror_loss;
  std::fill(batch.rnn_h0_mirror.begin(), batch.rnn_h0_mirror.end(), 0.f);
  const double from_zero = zero_start.update(batch).mirror_loss;
  EXPECT_GT(std::abs(from_h - from_zero), 1e-4 * from_h) << from_h << " vs " << from_zero;
  batch.rnn_h0_mirror.pop_back();
  try {
    zero_start.update(batch);
    ADD_FAILURE() << "a batch without every mirror start state was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mirror start-state values, expected"), std::string::npos)
        << e.what();
  }
}

// policy.symmetric: PPO on the symmetrised policy learns the same from a batch as from its
// mirror image (each row swapped with its mirror image, start states with theirs, actions
// mirrored): two trainers from the same seed end with the same weights. Trainers of the
// policy itself end apart, and the mirror loss is refused beside it.
TEST(PpoTrainer, SymmetricPolicyLearnsTheSameFromABatchAndItsMirrorImage) {
  for (const int units : {0, kUnits}) {
    SCOPED_TRACE(units ? "GRU" : "MLP");
    PpoConfig cfg;
    cfg.minibatch = 64;
    cfg.mini_epochs = 2;
    PpoBatch batch = units ? recurrent_batch(16, 8, 5) : synthetic_batch(128, 5);
    add_mirror_images(batch);
    std::mt19937_64 rng(17);
    std::normal_distribution<float> g(0.f, 0.5f);
    for (float& h : batch.rnn_h0_mirror) h = g(rng);
    PpoBatch mirrored = batch;
    std::swap(mirrored.obs, mirrored.obs_mirror);
    std::swap(mirrored.rnn_h0, mirrored.rnn_h0_mirror);
    for (std::size_t i = 0; i < mirrored.action.size(); ++i) {
      mirrored.action[i] *= kActionMirrorSign[i % kActionDim];
      mirrored.old_mu[i] *= kActionMirrorSign[i % kActionDim];
    }
    const PpoBatch probe = synthetic_batch(16, 99);
    std::vector<float> hidden_a(16 * static_cast<std::size_t>(units), 0.f), hidden_b = hidden_a;
    for (const bool symmetric : {true, false}) {
      PpoTrainer a(cfg, 3, units, symmetric), b(cfg, 3, units, symmetric);
      const PpoStats sa = a.update(batch), sb = b.update(mirrored);
      nets::PolicyInference pa(a.policy_blob()), pb(b.policy_blob());
      std::vector<float> ma(48), mb(48), va(16), vb(16);
      pa.act(probe.obs.data(), 16, ma.data(), va.data(), units ? hidden_a.data() : nullptr);
      pb.act(probe.obs.data(), 16, mb.data(), vb.data(), units ? hidden_b.data() : nullptr);
      double gap = 0;
      for (std::size_t i = 0; i < ma.size(); ++i)
        gap = std::max<double>(gap, std::abs(ma[i] - mb[i]));
      if (symmetric) {
        EXPECT_LT(gap, 1e-4) << "the symmetrised policy learnt differently from the mirror image";
        EXPECT_NEAR(sa.actor_loss, sb.actor_loss, 1e-5 * (1 + std::abs(sa.actor_loss)));
        EXPECT_NEAR(sa.kl, sb.kl, 1e-6 + 1e-4 * sa.kl);
      } else {
        EXPECT_GT(gap, 1e-3) << "the policy itself learnt the same: the test shows nothing";
      }
    }
  }
  PpoConfig both;
  both.mirror_coef = 0.1;
  try {
    PpoTrainer t(both, 1, 0, true);
    ADD_FAILURE() << "the mirror loss was taken beside policy.symmetric";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("symmetric by construction"), std::string::npos)
        << e.what();
  }
}

TEST(PpoTrainer, RecurrentAndMlpBatchesAreNotMixedUp) {
  PpoTrainer gru(PpoConfig{}, 1, kUnits), mlp(PpoConfig{}, 1);
  EXPECT_THROW(gru.update(synthetic_batch(64, 1)), std::invalid_argument);
  EXPECT_THROW(mlp.update(recurrent_batch(8, 8, 1)), std::invalid_argument);
  PpoBatch ragged = recurrent_batch(8, 8, 1);
  ragged.rnn_h0.pop_back();
  EXPECT_THROW(gru.update(ragged), std::invalid_argument);
  // An MLP checkpoint does not load as a GRU trainer's state, nor the reverse.
  EXPECT_THROW(gru.restore(mlp.checkpoint()), std::exception);
  EXPECT_THROW(mlp.restore(gru.checkpoint()), std::exception);
  EXPECT_THROW(mlp.restore_from_mlp(mlp.checkpoint()), std::invalid_argument);
  EXPECT_THROW(gru.restore_from_mlp(gru.checkpoint()), std::invalid_argument);
}

TEST(PpoTrainer, GruWarmStartedFromAnMlpActsAsTheMlp) {
  PpoConfig cfg;
  cfg.minibatch = 64;
  PpoTrainer mlp(cfg, 4);
  mlp.update(synthetic_batch(256, 3));
  PpoTrainer gru(cfg, 4, kUnits);
  gru.restore_from_mlp(mlp.checkpoint());
  EXPECT_EQ(gru.lr(), mlp.lr());
  const PpoBatch probe = synthetic_batch(16, 99);
  nets::PolicyInference m(mlp.policy_blob()), g(gru.policy_blob());
  std::vector<float> mm(48), mv(16), gm(48), gv(16);
  std::mt19937_64 rng(1);
  std::normal_distribution<float> noise(0.f, 1.f);
  std::vector<float> hidden(16 * kUnits);
  for (float& h : hidden) h = noise(rng);  // whatever the state: the h-columns are zero
  m.act(probe.obs.data(), 16, mm.data(), mv.data());
  g.act(probe.obs.data(), 16, gm.data(), gv.data(), hidden.data());
  for (int i = 0; i < 48; ++i) EXPECT_NEAR(gm[i], mm[i], 1e-5) << i;
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(gv[i], mv[i], 1e-4) << i;
  EXPECT_EQ(g.log_std(), m.log_std());
  // Adam's moments came along: the next update of the two trainers moves the shared
  // parameters alike at first (a fresh Adam would take full-lr steps). Measured by the
  // policies' means after one identical update on a batch where the GRU is still ignored.
  PpoConfig one = cfg;
  one.mini_epochs = 1;
  one.lr_schedule = "fixed";
  PpoTrainer m1(one, 4), g1(one, 4, kUnits), f1(one, 4, kUnits);
  m1.restore(mlp.checkpoint());
  g1.restore_from_mlp(mlp.checkpoint());
  {
    const Sections a = unpack_sections(mlp.checkpoint(), "t");
    const Sections b = unpack_sections(PpoTrainer(one, 4).checkpoint(), "t");
    Sections mixed = a;
    for (auto& [name, bytes] : mixed) {
      if (name == "adam") bytes = section(b, "adam", "t");
    }
    f1.restore_from_mlp(pack_sections(mixed));
  }
  const PpoBatch next = synthetic_batch(256, 8);
  const PpoBatch seq = as_sequences(next);
  m1.update(next);
  g1.update(seq);
  f1.update(seq);
  const auto drift = [&](PpoTrainer& t) {
    nets::PolicyInference p(t.policy_blob()), ref(m1.policy_blob());
    std::vector<float> a(48), v(16), b(48), w(16), h(16 * kUnits, 0.f);
    p.act(probe.obs.data(), 16, a.data(), v.data(), h.data());
    ref.act(probe.obs.data(), 16, b.data(), w.data());
    double d = 0;
    for (int i = 0; i < 48; ++i) d = std::max(d, double(std::abs(a[i] - b[i])));
    return d;
  };
  std::cerr << "warm start, max |mean - MLP's| after one update: with Adam moments " << drift(g1)
            << ", fresh Adam " << drift(f1) << "\n";
  EXPECT_LT(drift(g1), 0.5 * drift(f1)) << "with moments " << drift(g1) << ", fresh " << drift(f1);
}

// The first layer's weights of a trainer's policy (the GRU state's columns after kObsDim).
torch::Tensor first_layer_weight(const PpoTrainer& t, int units) {
  const std::vector<std::uint8_t> blob = t.policy_blob();
  nets::PolicyNet net(0.0, units);
  nets::load_module(*net, nets::blob_architecture(blob), blob);
  return std::dynamic_pointer_cast<torch::nn::LinearImpl>(net->net->trunk->ptr(0))
      ->weight.detach()
      .clone();
}

TEST(PpoTrainer, GruWarmStartMovesTheNewStateColumnsNoFasterThanTheirRow) {
  // Late in a run (here Adam step 1600, 1 - beta2^step = 0.8) a zero second moment in the
  // new h-columns made their first step (1 - beta1) sqrt(1 - beta2^step) / sqrt(1 - beta2)
  // = 2.8 lr, whatever the gradient. With their row's mean second moment they take the step
  // an old weight with that second moment would: here well under lr.
  PpoConfig cfg;
  cfg.minibatch = 64;
  cfg.lr_schedule = "fixed";
  PpoTrainer mlp(cfg, 4);
  for (int k = 0; k < 50; ++k) mlp.update(synthetic_batch(256, 300 + k));  // 50 x 4 x 8 steps
  PpoConfig one = cfg;
  one.minibatch = 256;  // the whole batch: one Adam step
  one.mini_epochs = 1;
  PpoTrainer gru(one, 4, kUnits);
  gru.restore_from_mlp(mlp.checkpoint());
  const double lr = gru.lr();
  const torch::Tensor before = first_layer_weight(gru, kUnits);
  gru.update(recurrent_batch(32, 8, 17));
  const torch::Tensor step = (first_layer_weight(gru, kUnits) - before).abs();
  const double new_cols = step.narrow(1, kObsDim, kUnits).max().item<double>();
  const double old_cols = step.narrow(1, 0, kObsDim).max().item<double>();
  std::cerr << "warm start, first step / lr: h-columns " << new_cols / lr
            << ", observation columns " << old_cols / lr << "\n";
  EXPECT_GT(new_cols, 0.0);
  EXPECT_LT(new_cols, 1.0 * lr);
}

// The policy's GRU-cell weights, flattened and concatenated, and its first layer's weight.
struct PolicyWeights {
  torch::Tensor gru, first_layer;
};
PolicyWeights policy_weights(const PpoTrainer& t, int units) {
  const std::vector<std::uint8_t> blob = t.policy_blob();
  nets::PolicyNet net(0.0, units);
  nets::load_module(*net, nets::blob_architecture(blob), blob);
  std::vector<torch::Tensor> flat;
  for (const torch::Tensor& p : net->net->gru->parameters()) flat.push_back(p.detach().flatten());
  return {torch::cat(flat),
          std::dynamic_pointer_cast<torch::nn::LinearImpl>(net->net->trunk->ptr(0))
              ->weight.detach()
              .clone()};
}

TEST(PpoTrainer, RnnLrScaleShrinksOnlyTheRecurrentWeightsStep) {
  // One Adam step (the whole batch, one mini-epoch, fixed lr) from the same seed: with
  // rnn_lr_scale 0.25 the GRU cell and the first layer's h-columns move by exactly a
  // quarter of what they move with 1, every other weight by the same amount; with 0 they
  // stay where they were.
  PpoConfig cfg;
  cfg.minibatch = 256;
  cfg.mini_epochs = 1;
  cfg.lr_schedule = "fixed";
  const PpoBatch batch = recurrent_batch(32, 8, 23);
  const auto step = [&](double scale) {
    PpoConfig c = cfg;
    c.rnn_lr_scale = scale;
    PpoTrainer t(c, 9, kUnits);
    const PolicyWeights before = policy_weights(t, kUnits);
    t.update(batch);
    const PolicyWeights after = policy_weights(t, kUnits);
    return PolicyWeights{after.gru - before.gru, after.first_layer - before.first_layer};
  };
  const PolicyWeights full = step(1.0), quarter = step(0.25), frozen = step(0.0);
  const double moved = full.gru.abs().max().item<double>();
  ASSERT_GT(moved, 0.5 * cfg.lr) << "the GRU must move for the ratio to mean anything";
  const auto h_cols = [](const torch::Tensor& w) { return w.narrow(1, kObsDim, kUnits); };
  const auto obs_cols = [](const torch::Tensor& w) { return w.narrow(1, 0, kObsDim); };
  EXPECT_LT((quarter.gru - 0.25 * full.gru).abs().max().item<double>(), 1e-3 * moved);
  EXPECT_LT(
      (h_cols(quarter.first_layer) - 0.25 * h_cols(full.first_layer)).abs().max().item<double>(),
      1e-3 * moved);
  EXPECT_GT(h_cols(full.first_layer).abs().max().item<double>(), 0.5 * cfg.lr);
  EXPECT_TRUE(torch::equal(obs_cols(quarter.first_layer), obs_cols(full.first_layer)));
  EXPECT_EQ(frozen.gru.abs().max().item<double>(), 0.0);
  EXPECT_EQ(h_cols(frozen.first_layer).abs().max().item<double>(), 0.0);
  EXPECT_TRUE(torch::equal(obs_cols(frozen.first_layer), obs_cols(full.first_layer)));
}

TEST(PpoTrainer, FrozenGruWarmStartTrainsAsTheMlp) {
  // With rnn_lr_scale 0 a GRU warm-started from an MLP keeps its h-columns at zero, so it is
  // the MLP as a function, and PPO on the same rows (as sequences) must move it as it moves
  // the MLP: several updates, 4 minibatches of 8 sequences each, KL-adaptive lr.
  PpoConfig cfg;
  cfg.minibatch = 64;
  PpoTrainer mlp(cfg, 4);
  for (int k = 0; k < 5; ++k) mlp.update(synthetic_batch(256, 40 + k));
  const PpoBatch probe = synthetic_batch(16, 99);
  for (const double clip : {0.0, 1.0}) {
    PpoConfig c = cfg;
    c.rnn_lr_scale = 0.0;
    c.grad_norm = clip;
    PpoTrainer m(c, 4), g(c, 4, kUnits);
    m.restore(mlp.checkpoint());
    g.restore_from_mlp(mlp.checkpoint());
    for (int k = 0; k < 6; ++k) {
      const PpoBatch rows = synthetic_batch(256, 60 + k);
      m.update(rows);
      g.update(as_sequences(rows));
    }
    nets::PolicyInference pm(m.policy_blob()), pg(g.policy_blob());
    std::vector<float> am(48), vm(16), ag(48), vg(16), h(16 * kUnits, 0.f);
    pm.act(probe.obs.data(), 16, am.data(), vm.data());
    pg.act(probe.obs.data(), 16, ag.data(), vg.data(), h.data());
    double d = 0;
    for (int i = 0; i < 48; ++i) d = std::max(d, double(std::abs(am[i] - ag[i])));
    std::cerr << "grad_norm " << clip << ": max |mean GRU - mean MLP| after 6 updates " << d
              << "\n";
    EXPECT_LT(d, 1e-4) << "grad_norm " << clip;
  }
}

TEST(PpoTrainer, ReportsTheGradientNormAndTheRecurrentWeightsShareOfIt) {
  // One minibatch, one pass. The MLP has no recurrent share. A frozen GRU warm-started from
  // it gets the MLP's gradient on every other weight (its h-columns are zero, so the GRU cell
  // gets none), so its norm is the MLP's with the h-columns' added in quadrature: the part
  // of the clipped norm that a frozen GRU spends on weights that do not train.
  PpoConfig cfg;
  cfg.minibatch = 256;
  cfg.mini_epochs = 1;
  cfg.rnn_lr_scale = 0.0;
  PpoTrainer mlp(cfg, 4);
  mlp.update(synthetic_batch(256, 40));
  PpoTrainer m(cfg, 4), g(cfg, 4, kUnits);
  m.restore(mlp.checkpoint());
  g.restore_from_mlp(mlp.checkpoint());
  const PpoBatch rows = synthetic_batch(256, 60);
  const PpoStats a = m.update(rows), b = g.update(as_sequences(rows));
  EXPECT_EQ(a.grad_norm_recurrent, 0.0);
  EXPECT_GT(a.grad_norm, 0.0);
  EXPECT_GT(b.grad_norm_recurrent, 0.0);
  const double sq = a.grad_norm * a.grad_norm + b.grad_norm_recurrent * b.grad_norm_recurrent;
  EXPECT_NEAR(b.grad_norm * b.grad_norm, sq, 1e-4 * sq);
  std::cerr << "gradient norm: MLP " << a.grad_norm << ", frozen GRU " << b.grad_norm
            << " (recurrent weights " << b.grad_norm_recurrent << ")\n";
}

// A memory task through the learner's own path (chunks, append_chunk, update): a cue
// c = +-1 is shown in one latent input at step 0 only, and every step of the 8-step episode
// pays -(a0 - c)^2. Without memory the best from step 1 on is a0 = 0 (error 1); a GRU can
// carry c. Returns the mean |mu0 - c| over steps 1..7 of the deterministic policy.
double memory_task_error(int units, int iterations) {
  constexpr int T = 8, S = 64;
  PpoConfig cfg;
  cfg.horizon = T;
  cfg.minibatch = 128;
  cfg.mini_epochs = 4;
  cfg.gamma = 0.9;
  PpoTrainer trainer(cfg, 21, units);
  std::mt19937_64 rng(5);
  std::normal_distribution<float> normal(0.f, 1.f);
  const auto rollout = [&](bool stochastic, msg::ExperienceChunkV2& c, std::vector<float>& cue) {
    nets::PolicyInference p(trainer.policy_blob());
    messages::resize_chunk(
        c, messages::ChunkShape{T, S, kObsDim, kActionDim, static_cast<std::uint32_t>(units)});
    const auto& ls = p.log_std();
    std::vector<float> obs(S * kObsDim), mean(S * kActionDim), value(S);
    std::vector<float> hidden(static_cast<std::size_t>(S * units), 0.f);
    cue.resize(S);
    for (float& x : cue) x = rng() % 2 ? 1.f : -1.f;
    double err = 0;
    for (int t = 0; t < T; ++t) {
      std::fill(obs.begin(), obs.end(), 0.f);
      for (int b = 0; b < S; ++b) {
        obs[static_cast<std::size_t>(b * kObsDim)] = static_cast<float>(t) / T;
        if (t == 0) obs[static_cast<std::size_t>(b * kObsDim + kStateDim)] = cue[b];
      }
      p.act(obs.data(), S, mean.data(), value.data(), units > 0 ? hidden.data() : nullptr);
      for (int b = 0; b < S; ++b) {
        const std::size_t row = static_cast<std::size_t>(t * S + b);
        float lp = 0;
        for (int k = 0; k < kActionDim; ++k) {
          const std::size_t i = static_cast<std::size_t>(b * kActionDim + k);
          const float eps = stochastic ? normal(rng) : 0.f;
          c.action()[row * kActionDim + k] = mean[i] + std::exp(ls[k]) * eps;
          c.action_mean()[row * kActionDim + k] = mean[i];
          lp += -0.5f * eps * eps - ls[k] - 0.5f * std::log(2.f * static_cast<float>(M_PI));
        }
        const float a0 = c.action()[row * kActionDim];
        c.reward()[row] = -(a0 - cue[b]) * (a0 - cue[b]);
        c.log_prob()[row] = lp;
        c.value()[row] = value[b];
        c.terminated()[row] = t == T - 1;
        if (t > 0) err += std::abs(mean[static_cast<std::size_t>(b * kActionDim)] - cue[b]);
      }
      std::copy(obs.begin(), obs.end(), c.obs().begin() + static_cast<long>(t * S * kObsDim));
    }
    c.action_log_std({ls[0], ls[1], ls[2]});
    return err / ((T - 1) * S);
  };
  msg::ExperienceChunkV2 c;
  std::vector<float> cue;
  PpoBatch batch;
  for (int it = 0; it < iterations; ++it) {
    batch.clear();
    for (int k = 0; k < 2; ++k) {
      rollout(true, c, cue);
      append_chunk(c, cfg, batch);
    }
    trainer.update(batch);
  }
  return rollout(false, c, cue);
}

TEST(PpoTrainer, RecurrentFirstPassGivesBackTheRolloutsPolicyAcrossResets) {
  // The learner's sequence forward (the chunk's start state, a reset before the step after
  // a done) must reproduce the means the actor acted with: with lr 0 the first pass's KL
  // against the chunk's behaviour policy is float rounding. The rollout here follows the
  // actor (actors/actor.cpp): the state is zeroed right after a step that ends an episode.
  // Measured: a reset one step late gives 3.3e-5 above the guard, zero start states 2.3e-5
  // (the tolerance is 1e-7).
  // The state inputs are 0, so the normaliser's first-pass update does not enter.
  constexpr int T = 8, S = 32;
  PpoConfig cfg = frozen();
  cfg.horizon = T;
  PpoTrainer trainer(cfg, 3, kUnits);
  nets::PolicyInference p(trainer.policy_blob());
  msg::ExperienceChunkV2 c;
  messages::resize_chunk(
      c, messages::ChunkShape{T, S, kObsDim, kActionDim, static_cast<std::uint32_t>(kUnits)});
  std::mt19937_64 rng(9);
  std::normal_distribution<float> normal(0.f, 1.f);
  std::vector<float> hidden(S * kUnits);
  for (float& h : hidden) h = 0.5f * normal(rng);  // the chunk starts inside episodes
  std::copy(hidden.begin(), hidden.end(), c.rnn_state().begin());
  const auto& ls = p.log_std();
  std::vector<float> obs(S * kObsDim, 0.f), mean(S * kActionDim), value(S);
  int dones = 0;
  for (int t = 0; t < T; ++t) {
    for (int b = 0; b < S; ++b) {
      for (int k = kStateDim; k < kObsDim; ++k) obs[b * kObsDim + k] = normal(rng);
    }
    p.act(obs.data(), S, mean.data(), value.data(), hidden.data());
    for (int b = 0; b < S; ++b) {
      const std::size_t row = static_cast<std::size_t>(t * S + b);
      for (int k = 0; k < kActionDim; ++k) {
        const std::size_t i = static_cast<std::size_t>(b * kActionDim + k);
        c.action()[row * kActionDim + k] = mean[i] + std::exp(ls[k]) * normal(rng);
        c.action_mean()[row * kActionDim + k] = mean[i];
      }
      c.value()[row] = value[b];
      c.reward()[row] = normal(rng);
      c.log_prob()[row] = -2.f;
      const bool done = t < T - 1 && (b + 3 * t) % 7 == 0;
      (b % 2 ? c.terminated() : c.truncated())[row] = done;
      if (done) {
        ++dones;
        std::fill_n(hidden.begin() + b * kUnits, kUnits, 0.f);  // as the actor does
      }
    }
    std::copy(obs.begin(), obs.end(), c.obs().begin() + static_cast<long>(t * S * kObsDim));
  }
  c.action_log_std({ls[0], ls[1], ls[2]});
  ASSERT_GT(dones, 20);
  PpoBatch batch;
  append_chunk(c, cfg, batch);
  const PpoStats stats = trainer.update(batch);
  // rl_games' KL keeps sigma + 1e-5 guards: two equal policies give 1.5e-5 over 3 actions.
  const double guard = 3 * (std::log(1 + 1e-5) + 0.5 / (1 + 1e-5) - 0.5);
  EXPECT_NEAR(stats.kl_first_epoch, guard, 1e-7);
  EXPECT_NEAR(stats.kl_behaviour, 0, 1e-7);
}

TEST(PpoTrainer, RecurrentPpoLearnsAMemoryTaskThatTheMlpCannot) {
  const double gru = memory_task_error(16, 60), mlp = memory_task_error(0, 60);
  std::cerr << "memory task, mean |mu0 - cue| over steps 1-7: GRU " << gru << ", MLP " << mlp
            << "\n";
  EXPECT_LT(gru, 0.3) << "MLP error " << mlp;
  EXPECT_GT(mlp, 0.8) << "GRU error " << gru;
}

}  // namespace
}  // namespace navrl::learner
