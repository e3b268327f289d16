// In-process DDS behaviour of the endpoint wrappers (the two-process tests live in
// tests/integration/).
#include "dds/endpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "controlPubSubTypes.h"
#include "messages/weights_codec.h"
#include "util/stop.h"
#include "weightsPubSubTypes.h"

namespace navrl::dds {
namespace {

using namespace std::chrono_literals;

RunConfig run_named(const std::string& name) {
  RunConfig r;
  r.run_id = name + "-" + std::to_string(getpid());
  return r;
}

class EndpointTest : public ::testing::TestWithParam<std::string> {
 protected:
  DdsConfig dds() const {
    DdsConfig d;
    d.profile = GetParam();
    return d;
  }
};

TEST_P(EndpointTest, LateReaderGetsLatestWeights) {
  const RunConfig run = run_named("late");
  Participant learner(run, dds());
  Writer<msg::WeightsPubSubType> writer(learner, TopicKind::kWeights);
  for (std::uint64_t v = 1; v <= 3; ++v) {
    ASSERT_TRUE(writer.write(messages::make_weights(run.run_id, msg::POLICY, v, "a",
                                                    std::vector<std::uint8_t>(1000, v))));
  }
  // The reader appears only now, in another participant.
  Participant actor(run, dds());
  Reader<msg::WeightsPubSubType> reader(actor, TopicKind::kWeights);
  ASSERT_TRUE(reader.wait_for_data(10s));
  msg::Weights got;
  ASSERT_TRUE(reader.take(got));
  EXPECT_EQ(got.version(), 3u);  // KEEP_LAST 1: only the newest is kept for late joiners
  EXPECT_FALSE(reader.take(got));
}

TEST_P(EndpointTest, LateReaderGetsTheEncoderAfterLaterPolicies) {
  // The encoder is written once (learner.vae_every 0), policies after it: KEEP_LAST 1 is per
  // kind, so a late joiner still receives that encoder beside the newest policy.
  const RunConfig run = run_named("late-encoder");
  Participant learner(run, dds());
  Writer<msg::WeightsPubSubType> writer(learner, TopicKind::kWeights);
  auto write = [&](msg::WeightsKind kind, std::uint64_t v) {
    ASSERT_TRUE(writer.write(
        messages::make_weights(run.run_id, kind, v, "a", std::vector<std::uint8_t>(1000, v))));
  };
  write(msg::POLICY, 1);
  write(msg::ENCODER, 1);
  for (std::uint64_t v = 2; v <= 4; ++v) write(msg::POLICY, v);
  Participant actor(run, dds());
  Reader<msg::WeightsPubSubType> reader(actor, TopicKind::kWeights);
  std::map<msg::WeightsKind, std::uint64_t> newest;
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (newest.size() < 2 && std::chrono::steady_clock::now() < until) {
    if (!reader.wait_for_data(100ms)) continue;
    msg::Weights got;
    while (reader.take(got)) newest[got.kind()] = got.version();
  }
  EXPECT_EQ(newest[msg::ENCODER], 1u);
  EXPECT_EQ(newest[msg::POLICY], 4u);
}

TEST_P(EndpointTest, RunsWithDifferentIdsDoNotMix) {
  Participant a(run_named("mix-a"), dds());
  Participant b(run_named("mix-b"), dds());
  Writer<msg::ControlPubSubType> writer(a, TopicKind::kControl);
  Reader<msg::ControlPubSubType> reader(b, TopicKind::kControl);
  msg::Control c;
  c.command(msg::STOP);
  ASSERT_TRUE(writer.write(c));
  EXPECT_FALSE(reader.wait_for_data(500ms));
  EXPECT_EQ(writer.matched_readers(), 0);
}

INSTANTIATE_TEST_SUITE_P(Profiles, EndpointTest, ::testing::Values("local", "builtin"));

TEST(Endpoint, WaitsReturnEarlyOnStopRequest) {
  Participant p(run_named("stop"), DdsConfig{});
  Reader<msg::ControlPubSubType> reader(p, TopicKind::kControl);
  std::thread stopper([] {
    std::this_thread::sleep_for(200ms);
    request_stop();
  });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(reader.wait_for_data(30s));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
  stopper.join();
  reset_stop();
}

TEST(Endpoint, ProfileFileWithoutDefaultNeedsAName) {
  const auto path = std::filesystem::temp_directory_path() / "navrl-nodefault.xml";
  std::ofstream(path) << R"(<?xml version="1.0"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="mine"><rtps><name>x</name></rtps></participant>
</profiles>)";
  DdsConfig d;
  d.profile = path.string();
  try {
    Participant p(run_named("xml"), d);
    FAIL();
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("dds.participant_profile"), std::string::npos);
  }
  d.participant_profile = "mine";
  Participant p(run_named("xml"), d);
  EXPECT_NE(p.description().find("[mine]"), std::string::npos);
  d.participant_profile = "absent";
  EXPECT_THROW(Participant(run_named("xml2"), d), DdsError);
}

TEST(Endpoint, UnresolvableDiscoveryServerIsAClearError) {
  DdsConfig d;
  d.discovery = "no-such-host.invalid:11811";
  try {
    Participant p(run_named("ds"), d);
    FAIL();
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-host.invalid"), std::string::npos);
  }
}

}  // namespace
}  // namespace navrl::dds
