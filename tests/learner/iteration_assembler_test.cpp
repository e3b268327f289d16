// The iteration assembler's rules: when an async or sync iteration is full, which records a
// sync iteration waits for, the settled order of records, and the chunk order it hands on.
#include "learner/iteration_assembler.h"

#include <gtest/gtest.h>

#include "messages/experience_layout.h"

namespace navrl::learner {
namespace {

PpoConfig ppo(const std::string& mode, int steps) {
  PpoConfig p;
  p.mode = mode;
  p.horizon = 8;
  p.steps_per_iteration = steps;
  return p;
}

// T=8, B=2: 16 transitions; `ends` of them end an episode; `frames` depth frames announced.
msg::ExperienceChunkV2 chunk(std::uint32_t actor, std::uint64_t seq, std::uint64_t policy,
                             int ends = 0, std::uint32_t frames = 0) {
  msg::ExperienceChunkV2 c;
  messages::resize_chunk(c, messages::ChunkShape{8, 2, kObsDim, kActionDim});
  c.run_id("r");
  c.actor_id(actor);
  c.sequence_number(seq);
  c.policy_version(policy);
  c.encoder_version(1);
  c.depth_frames(frames);
  for (int i = 0; i < ends; ++i) c.truncated()[static_cast<std::size_t>(2 * i)] = 1;
  messages::seal_chunk(c);
  return c;
}

msg::EpisodeEnd episode(std::uint32_t actor, std::uint64_t index, std::uint64_t policy) {
  msg::EpisodeEnd e;
  e.run_id("r");
  e.actor_id(actor);
  e.episode_index(index);
  e.policy_version(policy);
  return e;
}

msg::DepthFrame depth(std::uint32_t actor, std::uint64_t seq, std::uint64_t policy) {
  msg::DepthFrame f;
  f.run_id("r");
  f.actor_id(actor);
  f.sequence_number(seq);
  f.policy_version(policy);
  return f;
}

TEST(IterationAssembler, AsyncIsFullAtTheStepTargetAndTakesNoMore) {
  IterationAssembler a("r", ppo("async", 32));  // two chunks of 16
  msg::ExperienceChunkV2 c1 = chunk(0, 1, 5), c2 = chunk(1, 1, 4);
  EXPECT_EQ(a.add_chunk(c1, 5, 1), "");
  EXPECT_TRUE(a.wants_more());
  EXPECT_FALSE(a.full({}, 0, false));
  EXPECT_EQ(a.add_chunk(c2, 5, 1), "");
  EXPECT_FALSE(a.wants_more());
  EXPECT_TRUE(a.full({}, 0, false));
  const auto it = a.take();
  ASSERT_EQ(it.chunks.size(), 2u);
  EXPECT_EQ(it.chunks[0].actor_id(), 0u);     // arrival order
  EXPECT_DOUBLE_EQ(it.mean_policy_lag, 0.5);  // lags 0 and 1
  EXPECT_TRUE(a.empty());
  EXPECT_EQ(a.steps(), 0u);
}

TEST(IterationAssembler, SyncWaitsForEveryActorAliveAndSortsByActorAndSequence) {
  IterationAssembler a("r", ppo("sync", 64));
  const std::vector<std::uint32_t> alive = {0, 1};
  msg::ExperienceChunkV2 c[] = {chunk(1, 8, 3), chunk(0, 5, 3), chunk(1, 7, 3), chunk(0, 4, 3)};
  EXPECT_EQ(a.add_chunk(c[0], 3, 1), "");
  EXPECT_EQ(a.add_chunk(c[1], 3, 1), "");
  EXPECT_EQ(a.add_chunk(c[2], 3, 1), "");
  EXPECT_TRUE(a.wants_more());            // sync takes whatever is of this version
  EXPECT_FALSE(a.full(alive, 2, false));  // actor 0 has one of its two
  EXPECT_TRUE(a.full(alive, 2, /*from_log=*/true));
  EXPECT_EQ(a.add_chunk(c[3], 3, 1), "");
  EXPECT_TRUE(a.full(alive, 2, false));
  EXPECT_FALSE(a.full({0, 1, 2}, 2, false));  // a third actor joined: wait for it too
  msg::ExperienceChunkV2 stale = chunk(2, 1, 2);
  EXPECT_EQ(a.add_chunk(stale, 3, 1), "stale_policy");
  EXPECT_EQ(a.gate().dropped_total(), 1u);
  const auto it = a.take();
  ASSERT_EQ(it.chunks.size(), 4u);
  const std::pair<std::uint32_t, std::uint64_t> want[] = {{0, 4}, {0, 5}, {1, 7}, {1, 8}};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(it.chunks[i].actor_id(), want[i].first);
    EXPECT_EQ(it.chunks[i].sequence_number(), want[i].second);
  }
}

TEST(IterationAssembler, SyncRecordsAreCompleteWhenEveryAnnouncedOneArrived) {
  IterationAssembler a("r", ppo("sync", 32));
  // Actor 0 announces 2 episode ends and 1 depth frame, actor 1 one episode end.
  msg::ExperienceChunkV2 c0 = chunk(0, 1, 6, 2, 1), c1 = chunk(1, 1, 6, 1, 0);
  ASSERT_EQ(a.add_chunk(c0, 6, 1), "");
  ASSERT_EQ(a.add_chunk(c1, 6, 1), "");
  EXPECT_FALSE(a.records_complete());
  a.hold(episode(0, 10, 6));
  a.hold(episode(1, 3, 6));
  a.hold(episode(0, 11, 5));  // an older version's record counts for nothing here
  EXPECT_FALSE(a.records_complete());
  a.hold(episode(0, 12, 6));
  EXPECT_FALSE(a.records_complete());  // the depth frame is still missing
  a.hold(depth(0, 1, 6));
  EXPECT_TRUE(a.records_complete());
}

TEST(IterationAssembler, SettleReleasesThisVersionAndOlderInVersionActorIndexOrder) {
  IterationAssembler a("r", ppo("sync", 16));
  msg::ExperienceChunkV2 c = chunk(0, 1, 6);
  ASSERT_EQ(a.add_chunk(c, 6, 1), "");
  a.hold(episode(1, 2, 6));
  a.hold(episode(0, 9, 7));  // next version: waits
  a.hold(episode(0, 3, 6));
  a.hold(episode(2, 1, 5));
  a.hold(episode(0, 1, 6));
  a.hold(depth(1, 4, 6));
  a.hold(depth(0, 8, 6));
  a.hold(depth(0, 9, 7));
  const IterationAssembler::Settled s = a.settle();
  ASSERT_EQ(s.episodes.size(), 4u);
  const std::tuple<std::uint64_t, std::uint32_t, std::uint64_t> want[] = {
      {5, 2, 1}, {6, 0, 1}, {6, 0, 3}, {6, 1, 2}};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(std::make_tuple(s.episodes[i].policy_version(), s.episodes[i].actor_id(),
                              s.episodes[i].episode_index()),
              want[i])
        << i;
  }
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_EQ(s.frames[0].actor_id(), 0u);
  EXPECT_EQ(s.frames[1].actor_id(), 1u);
  // The version-7 records stay for the next iteration.
  a.take();
  msg::ExperienceChunkV2 next = chunk(0, 2, 7);
  ASSERT_EQ(a.add_chunk(next, 7, 1), "");
  const IterationAssembler::Settled later = a.settle();
  ASSERT_EQ(later.episodes.size(), 1u);
  EXPECT_EQ(later.episodes[0].episode_index(), 9u);
  EXPECT_EQ(later.frames.size(), 1u);
}

}  // namespace
}  // namespace navrl::learner
