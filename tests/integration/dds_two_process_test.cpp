// Two real processes over Fast DDS: this test plays the learner, navrl_test_actor_peer an
// actor. The learner publishes two 6 MB weight versions before the actor exists; the actor
// must receive the newest (TRANSIENT_LOCAL) intact, then stream 1000 chunks which must all
// arrive, in order, with valid checksums and the expected content.
#include <gtest/gtest.h>
#include <unistd.h>

#include <random>
#include <sstream>

#include "learner/learner_endpoints.h"
#include "messages/experience_layout.h"
#include "messages/weights_codec.h"
#include "util/subprocess.h"

namespace navrl {
namespace {

using namespace std::chrono_literals;

class TwoProcessTransport : public ::testing::TestWithParam<std::string> {};

TEST_P(TwoProcessTransport, ActorGetsLatestWeightsAndLearnerEveryChunkInOrder) {
  constexpr int kChunks = 1000;
  constexpr std::size_t kWeightsBytes = 6'000'000;
  RunConfig run;
  run.run_id = "twoproc-" + GetParam() + "-" + std::to_string(getpid());
  DdsConfig dds;
  dds.profile = GetParam();

  dds::Participant participant(run, dds);
  learner::LearnerEndpoints endpoints(participant);

  std::mt19937_64 rng(1);
  msg::Weights latest;
  for (std::uint64_t v = 1; v <= 2; ++v) {
    std::vector<std::uint8_t> blob(kWeightsBytes);
    for (auto& b : blob) b = static_cast<std::uint8_t>(rng());
    latest = messages::make_weights(run.run_id, msg::POLICY, v, "test/6MB", std::move(blob));
    ASSERT_TRUE(endpoints.weights.write(latest)) << endpoints.weights.last_error();
  }

  SpawnOptions spawn;
  spawn.capture_stdout = true;
  ChildProcess actor({NAVRL_TEST_ACTOR_PEER, run.run_id, GetParam(), std::to_string(kChunks)},
                     spawn);

  msg::ExperienceChunkV2 chunk;
  const messages::ChunkShape shape{8, 64, 77, 3};
  std::uint64_t expected_seq = 0;
  while (expected_seq < kChunks) {
    ASSERT_TRUE(endpoints.experience.wait_for_data(60s))
        << "no chunk " << expected_seq << " within 60 s";
    while (endpoints.experience.take(chunk)) {
      ASSERT_EQ(chunk.sequence_number(), expected_seq) << "out of order or lost";
      ASSERT_EQ(messages::check_chunk(chunk, &shape), "");
      ASSERT_EQ(chunk.policy_version(), 2u);
      // Content is the peer's known function of the sequence number.
      ASSERT_FLOAT_EQ(chunk.obs()[0], static_cast<float>(expected_seq));
      ASSERT_FLOAT_EQ(chunk.obs()[1001], static_cast<float>(expected_seq) + 1e-3f);
      ++expected_seq;
    }
  }
  const std::string out = actor.read_stdout();
  ASSERT_EQ(actor.wait(30s).value_or(-1), 0) << out;
  std::istringstream lines(out);
  std::string tag, sha;
  std::uint64_t version = 0;
  lines >> tag >> version >> sha;
  EXPECT_EQ(tag, "WEIGHTS");
  EXPECT_EQ(version, 2u);
  EXPECT_EQ(sha, to_hex(latest.sha256()));
  EXPECT_NE(out.find("SENT 1000"), std::string::npos) << out;
  EXPECT_EQ(endpoints.experience.lost_samples(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Profiles, TwoProcessTransport, ::testing::Values("local", "builtin"));

}  // namespace
}  // namespace navrl
