#include "dds/topics.h"

#include <gtest/gtest.h>

namespace navrl::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;

TEST(Topics, NamesArePrefixedByRunId) {
  EXPECT_EQ(topic_name("exp1", TopicKind::kExperience), "navrl/exp1/experience");
  EXPECT_EQ(topic_name("exp1", TopicKind::kWeights), "navrl/exp1/weights");
  EXPECT_NE(topic_name("a", TopicKind::kControl), topic_name("b", TopicKind::kControl));
}

TEST(Topics, EveryTopicIsReliable) {
  const DdsConfig cfg;
  for (TopicKind k : kAllTopics) {
    EXPECT_EQ(writer_qos(k, cfg).reliability().kind, fdds::RELIABLE_RELIABILITY_QOS)
        << topic_suffix(k);
    EXPECT_EQ(reader_qos(k, cfg).reliability().kind, fdds::RELIABLE_RELIABILITY_QOS)
        << topic_suffix(k);
  }
}

TEST(Topics, WeightsAndControlReachLateJoiners) {
  const DdsConfig cfg;
  for (TopicKind k : {TopicKind::kWeights, TopicKind::kControl}) {
    const auto w = writer_qos(k, cfg);
    EXPECT_EQ(w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
    EXPECT_EQ(reader_qos(k, cfg).durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
    EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(w.history().depth, 1);
  }
  EXPECT_EQ(writer_qos(TopicKind::kWeights, cfg).publish_mode().kind,
            fdds::ASYNCHRONOUS_PUBLISH_MODE);
  // One instance shared by every control writer: a foreign sample must not replace the
  // learner's in a reader before it is taken.
  EXPECT_GE(reader_qos(TopicKind::kControl, cfg).history().depth, 8);
}

TEST(Topics, ExperienceAppliesBackpressureInsteadOfDropping) {
  DdsConfig cfg;
  cfg.experience_writer_depth = 32;
  cfg.experience_reader_depth = 128;
  const auto w = writer_qos(TopicKind::kExperience, cfg);
  EXPECT_EQ(w.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(w.history().kind, fdds::KEEP_ALL_HISTORY_QOS);
  EXPECT_EQ(w.resource_limits().max_samples, 32);
  const auto r = reader_qos(TopicKind::kExperience, cfg);
  EXPECT_EQ(r.history().kind, fdds::KEEP_ALL_HISTORY_QOS);
  EXPECT_EQ(r.resource_limits().max_samples, 128);
}

TEST(Topics, DepthFramesKeepOnlyRecentOnes) {
  const DdsConfig cfg;
  EXPECT_EQ(writer_qos(TopicKind::kDepthFrame, cfg).history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(reader_qos(TopicKind::kDepthFrame, cfg).history().depth, cfg.depth_reader_depth);
}

TEST(Topics, KeyedAndDeepHistoriesGetRoomForThem) {
  // Fast DDS would silently cap KEEP_LAST at 400 samples per instance and 10 instances.
  DdsConfig cfg;
  cfg.depth_reader_depth = 1000;
  const auto depth = reader_qos(TopicKind::kDepthFrame, cfg).resource_limits();
  EXPECT_GE(depth.max_samples_per_instance, 1000);
  EXPECT_GE(depth.max_samples, 1000);
  const auto status = reader_qos(TopicKind::kActorStatus, cfg).resource_limits();
  EXPECT_GE(status.max_instances, 1000);  // one instance per actor
  EXPECT_GE(status.max_samples, status.max_instances);
  EXPECT_GE(writer_qos(TopicKind::kWeights, cfg).resource_limits().max_instances, 2);  // kinds
}

}  // namespace
}  // namespace navrl::dds
