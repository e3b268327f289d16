// Every IDL type serialises to CDR and back without loss.
#include <gtest/gtest.h>

#include <random>

#include "actor_statusPubSubTypes.h"
#include "controlPubSubTypes.h"
#include "depth_framePubSubTypes.h"
#include "episode_endPubSubTypes.h"
#include "experience_chunkPubSubTypes.h"
#include "messages/cdr.h"
#include "messages/experience_layout.h"
#include "messages/weights_codec.h"
#include "weightsPubSubTypes.h"

namespace navrl::messages {
namespace {

std::mt19937_64 rng(7);

template <class T>
void fill(std::vector<T>& v) {
  for (T& x : v) x = static_cast<T>(rng() % 1000) / static_cast<T>(7);
}

template <class PubSubType>
void expect_round_trip(const typename PubSubType::type& m) {
  const std::vector<std::uint8_t> bytes = to_cdr<PubSubType>(m);
  ASSERT_FALSE(bytes.empty());
  typename PubSubType::type back;
  ASSERT_TRUE(from_cdr<PubSubType>(bytes.data(), bytes.size(), back));
  EXPECT_TRUE(back == m);
  // And the bytes of the copy are the same bytes.
  EXPECT_EQ(to_cdr<PubSubType>(back), bytes);
  // A truncated encoding is refused, not misread.
  typename PubSubType::type partial;
  EXPECT_FALSE(from_cdr<PubSubType>(bytes.data(), bytes.size() / 2, partial));
}

TEST(IdlRoundTrip, ExperienceChunk) {
  msg::ExperienceChunkV2 c;
  resize_chunk(c, ChunkShape{8, 4, 77, 3});
  c.run_id("run-a");
  c.actor_id(3);
  c.sequence_number(99);
  c.policy_version(12);
  c.encoder_version(4);
  c.curriculum_level(5);
  c.stamp_ns(123456789);
  fill(c.obs());
  fill(c.action());
  fill(c.action_mean());
  fill(c.action_log_std());
  fill(c.log_prob());
  fill(c.value());
  fill(c.reward());
  c.terminated()[3] = 1;
  c.truncated()[5] = 1;
  fill(c.last_obs());
  fill(c.last_value());
  seal_chunk(c);
  expect_round_trip<msg::ExperienceChunkV2PubSubType>(c);
}

TEST(IdlRoundTrip, DepthFrame) {
  msg::DepthFrame f;
  resize_depth_frame(f, 128, 72);
  f.run_id("run-a");
  f.actor_id(1);
  f.env_id(17);
  f.sequence_number(5);
  f.policy_version(2);
  f.encoder_version(1);
  f.max_range_mm(10000);
  fill(f.depth_mm());
  seal_depth_frame(f);
  expect_round_trip<msg::DepthFramePubSubType>(f);
}

TEST(IdlRoundTrip, Weights) {
  std::vector<std::uint8_t> blob(100000);
  fill(blob);
  expect_round_trip<msg::WeightsPubSubType>(make_weights(
      "run-a", msg::ENCODER, 7, "vae/fast", std::move(blob), {"01.0f.aa|0.0.1.c1", 5}));
}

TEST(IdlRoundTrip, EpisodeEnd) {
  msg::EpisodeEnd e;
  e.run_id("run-a");
  e.actor_id(2);
  e.env_id(9);
  e.episode_index(31);
  e.policy_version(8);
  e.encoder_version(3);
  e.curriculum_level(4);
  e.outcome(msg::COLLISION);
  e.length_steps(57);
  e.episode_return(-1.25f);
  e.final_goal_distance_m(3.5f);
  e.goal_reached(false);
  e.goal_W({7.f, 0.5f, 1.5f});
  e.trajectory_W().resize(58 * 3);
  fill(e.trajectory_W());
  expect_round_trip<msg::EpisodeEndPubSubType>(e);
}

TEST(IdlRoundTrip, ActorStatus) {
  msg::ActorStatus s;
  s.run_id("run-a");
  s.actor_id(4);
  s.hostname("host-1");
  s.pid(4242);
  s.sequence_number(10);
  s.state(msg::RUNNING);
  s.num_envs(64);
  s.env_steps_per_s(1234.5f);
  s.env_steps_total(1000000);
  s.episodes_total(900);
  s.chunks_sent(2000);
  s.write_failures(1);
  s.weights_rejected(2);
  s.policy_version(20);
  s.encoder_version(3);
  s.policy_lag(1);
  s.curriculum_level(2);
  s.refused_control(3);
  s.refused_weights(4);
  expect_round_trip<msg::ActorStatusPubSubType>(s);
}

TEST(IdlRoundTrip, Control) {
  msg::Control c;
  c.run_id("run-a");
  c.sequence_number(3);
  c.stamp_ns(99);
  c.command(msg::PAUSE);
  c.curriculum_level(6);
  c.target_actor(-1);
  c.learner_guid("01.0f.aa.bb.cc.dd.00.00.01.00.00.00|0.0.1.c1");
  c.learner_epoch(1765890000123456789ULL);
  expect_round_trip<msg::ControlPubSubType>(c);
}

TEST(IdlRoundTrip, GarbageIsRefused) {
  const std::vector<std::uint8_t> garbage = {0x00, 0x01, 0x00, 0x00, 0xff, 0xff, 0xff, 0x7f, 1, 2};
  msg::ExperienceChunkV2 c;
  EXPECT_FALSE(from_cdr<msg::ExperienceChunkV2PubSubType>(garbage.data(), garbage.size(), c));
  msg::Weights w;
  EXPECT_FALSE(from_cdr<msg::WeightsPubSubType>(garbage.data(), 0, w));
}

}  // namespace
}  // namespace navrl::messages
