// The learner's chunk gate (every drop reason, sync vs async lag), the record gate, GAE assembly
// into a batch, episode windows and the curriculum's promotion rule.
#include "learner/experience.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "learner/episode_stats.h"
#include "messages/experience_layout.h"
#include "sim/observation_layout.h"

namespace navrl::learner {
namespace {

msg::ExperienceChunkV2 chunk(std::uint64_t policy, std::uint64_t encoder, std::uint32_t T = 8) {
  msg::ExperienceChunkV2 c;
  messages::resize_chunk(c, messages::ChunkShape{T, 2, 77, 3});
  c.run_id("r");
  c.policy_version(policy);
  c.encoder_version(encoder);
  for (std::size_t i = 0; i < c.reward().size(); ++i) c.reward()[i] = 1.f;
  messages::seal_chunk(c);
  return c;
}

TEST(ChunkGate, AcceptsCurrentAndCountsEveryDropReason) {
  PpoConfig ppo;
  ppo.mode = "async";
  ppo.max_policy_lag = 2;
  ChunkGate gate("r", ppo);
  EXPECT_EQ(gate.admit(chunk(5, 3), 5, 3), "");
  EXPECT_EQ(gate.admit(chunk(3, 2), 5, 3), "");  // lag 2 policy, 1 encoder: allowed

  msg::ExperienceChunkV2 wrong_run = chunk(5, 3);
  wrong_run.run_id("other");
  EXPECT_EQ(gate.admit(wrong_run, 5, 3), "wrong_run");

  msg::ExperienceChunkV2 corrupt = chunk(5, 3);
  corrupt.obs()[10] = 1.f;  // checksum no longer matches
  EXPECT_EQ(gate.admit(corrupt, 5, 3), "malformed");
  EXPECT_NE(gate.last_detail().find("checksum"), std::string::npos);

  msg::ExperienceChunkV2 nan = chunk(5, 3);
  nan.reward()[0] = std::nanf("");
  messages::seal_chunk(nan);
  EXPECT_EQ(gate.admit(nan, 5, 3), "malformed");

  msg::ExperienceChunkV2 truncated = chunk(5, 3);
  truncated.obs().resize(10);
  EXPECT_EQ(gate.admit(truncated, 5, 3), "malformed");

  EXPECT_EQ(gate.admit(chunk(5, 3, /*T=*/4), 5, 3), "shape");
  EXPECT_EQ(gate.admit(chunk(6, 3), 5, 3), "future_version");
  EXPECT_EQ(gate.admit(chunk(2, 3), 5, 3), "stale_policy");
  EXPECT_EQ(gate.admit(chunk(5, 1), 5, 3), "stale_encoder");

  EXPECT_EQ(gate.dropped_total(), 8u);
  EXPECT_EQ(gate.dropped().at("malformed"), 3u);
  EXPECT_EQ(gate.dropped().at("stale_policy"), 1u);
}

TEST(ChunkGate, SyncAcceptsOnlyTheCurrentVersions) {
  PpoConfig ppo;
  ppo.mode = "sync";
  ChunkGate gate("r", ppo);
  EXPECT_EQ(gate.admit(chunk(5, 3), 5, 3), "");
  EXPECT_EQ(gate.admit(chunk(4, 3), 5, 3), "stale_policy");
  EXPECT_EQ(gate.admit(chunk(5, 2), 5, 3), "stale_encoder");
}

TEST(AppendChunk, FlattensTransitionsWithGae) {
  PpoConfig ppo;
  ppo.gamma = 0.5;
  ppo.lambda = 1.0;
  msg::ExperienceChunkV2 c = chunk(1, 1, 2);  // T=2, B=2, rewards 1, values 0, last_value 0
  c.action_log_std({0.1f, 0.2f, 0.3f});
  PpoBatch batch;
  append_chunk(c, ppo, batch);
  append_chunk(c, ppo, batch);
  ASSERT_EQ(batch.size(), 8u);
  EXPECT_EQ(batch.obs.size(), 8u * 77);
  EXPECT_EQ(batch.old_log_std.size(), 8u * 3);
  EXPECT_FLOAT_EQ(batch.old_log_std[3 * 5 + 2], 0.3f);
  // A_1 = 1, A_0 = 1 + 0.5 * 1 = 1.5 (rows t*B + b).
  EXPECT_FLOAT_EQ(batch.advantage[0], 1.5f);
  EXPECT_FLOAT_EQ(batch.advantage[3], 1.0f);
  EXPECT_FLOAT_EQ(batch.returns[4], 1.5f);
}

TEST(AppendChunk, RecurrentChunksBecomeSequencesWithStartStatesAndResets) {
  PpoConfig ppo;
  ppo.gamma = 0.5;
  ppo.lambda = 1.0;
  msg::ExperienceChunkV2 c;
  messages::resize_chunk(c, messages::ChunkShape{3, 2, 77, 3, 2});  // T=3, B=2, H=2
  c.run_id("r");
  for (std::size_t i = 0; i < c.obs().size(); ++i) c.obs()[i] = static_cast<float>(i / 77);
  for (std::size_t i = 0; i < c.reward().size(); ++i) c.reward()[i] = 1.f;
  c.terminated()[1 * 2 + 1] = 1;  // env 1 collides at t=1: its state is reset before t=2
  c.rnn_state({0.5f, -0.5f, 2.f, 3.f});
  messages::seal_chunk(c);
  PpoBatch batch;
  append_chunk(c, ppo, batch);
  ASSERT_EQ(batch.size(), 6u);
  EXPECT_EQ(batch.rnn_units, 2);
  EXPECT_EQ(batch.seq_len, 3);
  // Sequence-major: row s*T + t holds env s's step t, whose obs is row t*B + s of the chunk.
  for (int s = 0; s < 2; ++s) {
    for (int t = 0; t < 3; ++t) {
      EXPECT_FLOAT_EQ(batch.obs[static_cast<std::size_t>(s * 3 + t) * 77], t * 2 + s);
    }
  }
  EXPECT_EQ(batch.rnn_h0, (std::vector<float>{0.5f, -0.5f, 2.f, 3.f}));
  EXPECT_EQ(batch.reset, (std::vector<std::uint8_t>{0, 0, 0, 0, 0, 1}));
  // Env 0, no ends: A_2 = 1, A_1 = 1.5, A_0 = 1.75. Env 1 ends at t=1: A_1 = 1, A_0 = 1.5,
  // and t=2 starts a new episode: A_2 = 1.
  const std::vector<float> want = {1.75f, 1.5f, 1.f, 1.5f, 1.f, 1.f};
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_FLOAT_EQ(batch.advantage[i], want[i]) << i;

  // The gate wants the policy's state size.
  ppo.horizon = 3;
  ChunkGate gru3("r", ppo, 2), mlp3("r", ppo, 0);
  EXPECT_EQ(gru3.admit(c, 0, 0), "");
  EXPECT_EQ(mlp3.admit(c, 0, 0), "shape");
  EXPECT_NE(mlp3.last_detail().find("rnn_units=2, expected"), std::string::npos);
}

// ppo.mirror_coef > 0: chunks carry [s | z | z_m] (obs_dim 141); the batch gets o = [s | z]
// and its mirror image [M s | z_m], in both layouts; the gate wants the width the run sends.
TEST(AppendChunk, MirrorChunksGiveEachRowItsMirrorImage) {
  PpoConfig ppo;
  ppo.horizon = 3;
  ppo.mirror_coef = 0.5;
  for (const std::uint32_t H : {0u, 2u}) {
    msg::ExperienceChunkV2 c;
    messages::resize_chunk(c, messages::ChunkShape{3, 2, kMirrorChunkObsDim, 3, H});  // T=3, B=2
    c.run_id("r");
    for (std::size_t i = 0; i < c.obs().size(); ++i) {
      c.obs()[i] = static_cast<float>(i % kMirrorChunkObsDim) + 1000.f * (i / kMirrorChunkObsDim);
    }
    // Recurrent: rnn_state holds h [B][H], then h_m [B][H], the state on the mirror images.
    ASSERT_EQ(c.rnn_state().size(), 2u * 2 * H);
    for (std::size_t i = 0; i < c.rnn_state().size(); ++i) c.rnn_state()[i] = 0.5f * i;
    messages::seal_chunk(c);
    ChunkGate mirror_on("r", ppo, static_cast<int>(H));
    EXPECT_EQ(mirror_on.admit(c, 0, 0), "");
    PpoConfig plain = ppo;
    plain.mirror_coef = 0;
    ChunkGate mirror_off("r", plain, static_cast<int>(H));
    EXPECT_EQ(mirror_off.admit(c, 0, 0), "shape");
    EXPECT_NE(mirror_off.last_detail().find("obs_dim=141 act_dim=3"), std::string::npos)
        << mirror_off.last_detail();

    PpoBatch batch;
    append_chunk(c, ppo, batch);
    ASSERT_EQ(batch.obs.size(), 6u * kObsDim);
    ASSERT_EQ(batch.obs_mirror.size(), batch.obs.size());
    for (std::size_t r = 0; r < 6; ++r) {
      // The chunk row of batch row r: recurrent batches are env-major (row s*T + t is env s's
      // step t, chunk row t*B + s).
      const std::size_t row = H == 0 ? r : (r % 3) * 2 + r / 3;
      const float base = 1000.f * static_cast<float>(row);
      for (int k = 0; k < kObsDim; ++k) {
        EXPECT_EQ(batch.obs[r * kObsDim + k], base + k);
      }
      for (int k = 0; k < kStateDim; ++k) {
        EXPECT_EQ(batch.obs_mirror[r * kObsDim + k], kStateMirrorSign[k] * (base + k));
      }
      for (int k = 0; k < kLatentDim; ++k) {
        EXPECT_EQ(batch.obs_mirror[r * kObsDim + kStateDim + k], base + kObsDim + k);
      }
    }
    if (H > 0) {
      EXPECT_EQ(batch.rnn_h0, (std::vector<float>{0.f, 0.5f, 1.f, 1.5f}));
      EXPECT_EQ(batch.rnn_h0_mirror, (std::vector<float>{2.f, 2.5f, 3.f, 3.5f}));
    } else {
      EXPECT_TRUE(batch.rnn_h0_mirror.empty());
    }
  }
  // A 77-wide chunk in a run with the mirror loss is refused as well.
  EXPECT_EQ(ChunkGate("r", ppo).admit(chunk(0, 0, 3), 0, 0), "shape");
}

EpisodeRecord episode(int level, sim::Outcome o, bool goal) {
  EpisodeRecord r;
  r.level = level;
  r.outcome = o;
  r.goal_reached = goal;
  r.episode_return = goal ? 100 : -10;
  r.length_steps = 50;
  return r;
}

TEST(EpisodeWindow, RatesOverTheLastEpisodes) {
  EpisodeWindow w(4);
  w.add(episode(0, sim::Outcome::kCollision, false));  // falls out of the window
  w.add(episode(0, sim::Outcome::kTimeout, true));
  w.add(episode(0, sim::Outcome::kTimeout, false));
  w.add(episode(0, sim::Outcome::kOutOfBounds, false));
  w.add(episode(0, sim::Outcome::kCollision, false));
  const OutcomeRates r = w.rates();
  EXPECT_EQ(r.episodes, 4u);
  EXPECT_DOUBLE_EQ(r.timeout, 0.5);
  EXPECT_DOUBLE_EQ(r.collision, 0.25);
  EXPECT_DOUBLE_EQ(r.out_of_bounds, 0.25);
  EXPECT_DOUBLE_EQ(r.goal_reached, 0.25);
  EXPECT_DOUBLE_EQ(r.mean_return, (100 - 30) / 4.0);
}

TEST(Curriculum, PromotesWhenTheFullWindowPassesTheThreshold) {
  Curriculum c(0, 2, "goal_reached", 0.9, 10);
  for (int i = 0; i < 9; ++i) c.add(episode(0, sim::Outcome::kTimeout, true));
  EXPECT_FALSE(c.passed());  // 9 of 10 episodes seen: the window is not full yet
  c.add(episode(1, sim::Outcome::kTimeout, true));  // another level: ignored
  EXPECT_FALSE(c.passed());
  c.add(episode(0, sim::Outcome::kCollision, false));
  EXPECT_TRUE(c.passed());                           // 9/10 = 0.9
  c.add(episode(0, sim::Outcome::kTimeout, false));  // timeout but not at the goal
  EXPECT_FALSE(c.passed());                          // 8/10
  EXPECT_TRUE(c.promote());
  EXPECT_EQ(c.level(), 1);
  EXPECT_EQ(c.episodes_at_level(), 0u);
  EXPECT_TRUE(c.promote());
  EXPECT_FALSE(c.promote());  // max level 2
  EXPECT_EQ(c.level(), 2);

  Curriculum thesis_metric(0, 7, "timeout", 0.5, 2);
  thesis_metric.add(episode(0, sim::Outcome::kTimeout, false));
  thesis_metric.add(episode(0, sim::Outcome::kCollision, false));
  EXPECT_TRUE(thesis_metric.passed());
}

TEST(Curriculum, CheckpointTextRoundTrip) {
  Curriculum c(1, 7, "goal_reached", 0.5, 3);
  c.add(episode(1, sim::Outcome::kTimeout, true));
  c.add(episode(1, sim::Outcome::kCollision, false));
  Curriculum r(0, 7, "goal_reached", 0.5, 3);
  r.restore(c.serialize());
  EXPECT_EQ(r.level(), 1);
  EXPECT_EQ(r.episodes_at_level(), 2u);
  EXPECT_DOUBLE_EQ(r.success_rate(), 0.5);
  r.add(episode(1, sim::Outcome::kTimeout, true));
  EXPECT_TRUE(r.passed());

  EpisodeWindow w(10), back(10);
  w.add(episode(3, sim::Outcome::kOutOfBounds, false));
  back.restore(w.serialize());
  EXPECT_DOUBLE_EQ(back.rates().out_of_bounds, 1.0);
  EXPECT_DOUBLE_EQ(back.rates().mean_return, -10.0);
  EXPECT_THROW(back.restore("2\n0 9 0 1 1 1\n"), std::runtime_error);
}

}  // namespace
}  // namespace navrl::learner

namespace navrl::learner {
namespace {

msg::EpisodeEnd end_of(const std::string& run, msg::EpisodeOutcome o) {
  msg::EpisodeEnd e;
  e.run_id(run);
  e.outcome(o);
  return e;
}

TEST(RecordGate, DropsAndCountsForeignRunsUnknownOutcomesAndWrongFrames) {
  std::ostringstream log;
  RecordGate gate("r", 4, 2, log);
  EXPECT_TRUE(gate.admit(end_of("r", msg::COLLISION)));
  EXPECT_FALSE(gate.admit(end_of("other", msg::TIMEOUT)));
  // A corrupt outcome is dropped, not read as TIMEOUT (the thesis' success).
  EXPECT_FALSE(gate.admit(end_of("r", static_cast<msg::EpisodeOutcome>(9))));
  EXPECT_EQ(gate.dropped_episode_ends(), 2u);
  EXPECT_NE(log.str().find("unknown outcome 9"), std::string::npos) << log.str();

  msg::DepthFrame f;
  messages::resize_depth_frame(f, 4, 2);
  f.run_id("r");
  f.max_range_mm(10000);
  messages::seal_depth_frame(f);
  EXPECT_TRUE(gate.admit(f));
  msg::DepthFrame wide;
  messages::resize_depth_frame(wide, 8, 2);
  wide.run_id("r");
  wide.max_range_mm(10000);
  messages::seal_depth_frame(wide);
  EXPECT_FALSE(gate.admit(wide));
  EXPECT_EQ(gate.dropped_depth_frames(), 1u);
  EXPECT_NE(log.str().find("8x2 pixels, expected 4x2"), std::string::npos) << log.str();
}

}  // namespace
}  // namespace navrl::learner
