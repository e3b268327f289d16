// learner.init_from: a new run starts from the policy file the learner wrote (what
// deploy/models/ commits) with the trainer state, VAE, level and counters of the old run; a
// policy file without trainer state and a damaged file are refused with a clear message.
#include "learner/training_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "nets/policy_inference.h"
#include "support/ppo_batch.h"
#include "util/sections.h"

namespace navrl::learner {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "navrl_training_state_test";
  fs::create_directories(dir);
  return dir / name;
}

TEST(TrainingState, InitFromAPolicyFileTakesItsTrainerVaeLevelAndCounters) {
  Config a_cfg;
  a_cfg.run.seed = 11;
  TrainingState a(a_cfg);
  a.load_vae();
  a.set_level(3);
  a.update(synthetic_batch(static_cast<std::size_t>(a_cfg.ppo.steps_per_iteration), 5), 0);
  const fs::path file = temp_file("policy.ckpt");
  write_file_atomic(file.string(), nets::encode_policy_file(a.policy_file(1234.5)));

  Config b_cfg;
  b_cfg.run.seed = 22;  // other initial weights: equality below means they were loaded
  TrainingState fresh(b_cfg);
  ASSERT_NE(fresh.policy_blob(), a.policy_blob());
  ASSERT_NE(fresh.encoder_blob(), a.encoder_blob());

  TrainingState b(b_cfg);
  b.init_from(file.string());
  EXPECT_EQ(b.policy_blob(), a.policy_blob());
  EXPECT_EQ(b.encoder_blob(), a.encoder_blob());
  const Sections ta = unpack_sections(a.policy_file(0).trainer, "a");
  const Sections tb = unpack_sections(b.policy_file(0).trainer, "b");
  for (const auto& [name, bytes] : ta) {
    // Adam's archive is not byte-stable across a load; its state shows in the next update.
    if (name != "adam") {
      EXPECT_EQ(tb.at(name), bytes) << name;
    }
  }
  EXPECT_EQ(b.level(), 3);
  EXPECT_EQ(b.iteration(), 1u);
  EXPECT_EQ(b.policy_version(), a.policy_version());
  EXPECT_EQ(b.wall_offset_s(), 1234.5);
  // Same Adam moments, lr and normaliser counts: the next update is the same update.
  const PpoBatch next = synthetic_batch(static_cast<std::size_t>(a_cfg.ppo.steps_per_iteration), 5);
  const PpoStats sa = a.update(next, 0), sb = b.update(next, 0);
  EXPECT_EQ(sa.actor_loss, sb.actor_loss);
  EXPECT_EQ(sa.lr, sb.lr);
  EXPECT_EQ(b.policy_blob(), a.policy_blob());
}

// With ppo.ema_decay the file holds the weights' average: eval flies it (read_policy_file)
// and a run started from the file trains on from it.
TEST(TrainingState, APolicyFileOfAnAveragingRunHoldsTheAverage) {
  Config cfg;
  cfg.ppo.ema_decay = 0.5;
  TrainingState a(cfg);
  a.load_vae();
  for (std::uint64_t it = 0; it < 2; ++it)
    a.update(synthetic_batch(static_cast<std::size_t>(cfg.ppo.steps_per_iteration), it), 0);
  const nets::PolicyFile p = a.policy_file(0);
  ASSERT_NE(p.policy, a.policy_blob());  // the average of two different updates
  const fs::path file = temp_file("averaged.ckpt");
  write_file_atomic(file.string(), nets::encode_policy_file(p));
  EXPECT_EQ(nets::read_policy_file(file.string()).policy, p.policy);
  TrainingState b(cfg);
  b.init_from(file.string());
  EXPECT_EQ(b.policy_blob(), p.policy);
}

// learner.init_sigma_min re-opens exploration: sigmas below it are raised to it, the rest of
// the policy (its means) is the file's.
TEST(TrainingState, InitFromRaisesTheSigmasBelowInitSigmaMin) {
  Config cfg;
  cfg.ppo.initial_log_std = -2.0;  // sigma 0.135
  TrainingState a(cfg);
  a.load_vae();
  a.update(synthetic_batch(static_cast<std::size_t>(cfg.ppo.steps_per_iteration), 5), 0);
  const fs::path file = temp_file("narrow.ckpt");
  write_file_atomic(file.string(), nets::encode_policy_file(a.policy_file(0)));
  nets::PolicyInference trained(a.policy_blob());

  Config low = cfg;
  low.learner.init_sigma_min = 0.01;  // below every sigma: nothing changes
  TrainingState kept(low);
  kept.init_from(file.string());
  EXPECT_EQ(kept.policy_blob(), a.policy_blob());

  Config high = cfg;
  high.learner.init_sigma_min = 0.3;
  TrainingState raised(high);
  raised.init_from(file.string());
  nets::PolicyInference p(raised.policy_blob());
  const PpoBatch probe = synthetic_batch(8, 9);
  std::vector<float> m0(8 * 3), m1(8 * 3), v(8);
  trained.act(probe.obs.data(), 8, m0.data(), v.data());
  p.act(probe.obs.data(), 8, m1.data(), v.data());
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(trained.log_std()[k], std::log(0.3f)) << k;
    EXPECT_NEAR(p.log_std()[k], std::log(0.3f), 1e-6) << k;
  }
  EXPECT_EQ(m1, m0);  // the means are the file's
}

TEST(TrainingState, InitFromRefusesAPolicyWithoutTrainerStateAndDamagedFiles) {
  Config cfg;
  TrainingState a(cfg);
  a.load_vae();
  nets::PolicyFile p = a.policy_file(0);
  p.trainer.clear();  // what eval needs, but not enough to train on
  const fs::path slim = temp_file("slim.ckpt");
  write_file_atomic(slim.string(), nets::encode_policy_file(p));
  TrainingState b(cfg);
  try {
    b.init_from(slim.string());
    FAIL() << "a policy without trainer state was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("PPO trainer state"), std::string::npos) << e.what();
  }
  // The slim file still serves evaluation.
  EXPECT_EQ(nets::read_policy_file(slim.string()).policy, a.policy_blob());

  std::vector<std::uint8_t> bytes = read_file(temp_file("slim.ckpt").string());
  bytes.resize(bytes.size() / 2);
  const fs::path cut = temp_file("cut.ckpt");
  write_file_atomic(cut.string(), bytes);
  try {
    b.init_from(cut.string());
    FAIL() << "a truncated file was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(cut.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace navrl::learner
