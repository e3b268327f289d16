#include "dds/topics.h"

namespace navrl::dds {

namespace fdds = eprosima::fastdds::dds;

const char* topic_suffix(TopicKind kind) {
  switch (kind) {
    case TopicKind::kExperience:
      return "experience";
    case TopicKind::kDepthFrame:
      return "depth";
    case TopicKind::kWeights:
      return "weights";
    case TopicKind::kEpisodeEnd:
      return "episode_end";
    case TopicKind::kActorStatus:
      return "actor_status";
    case TopicKind::kControl:
      return "control";
  }
  return "unknown";
}

std::string topic_name(const std::string& run_id, TopicKind kind) {
  return "navrl/" + run_id + "/" + topic_suffix(kind);
}

namespace {
constexpr int kEpisodeEndDepth = 256;
constexpr int kMaxActors = 4096;

eprosima::fastrtps::Duration_t millis(int ms) {
  return eprosima::fastrtps::Duration_t(ms / 1000, (ms % 1000) * 1000000u);
}

void keep_all_bounded(fdds::HistoryQosPolicy& history, fdds::ResourceLimitsQosPolicy& limits,
                      int depth) {
  history.kind = fdds::KEEP_ALL_HISTORY_QOS;
  limits.max_samples = depth;
  limits.max_instances = 1;
  limits.max_samples_per_instance = depth;
  limits.allocated_samples = std::min(depth, 16);
}

void keep_last(fdds::HistoryQosPolicy& history, fdds::ResourceLimitsQosPolicy& limits, int depth) {
  history.kind = fdds::KEEP_LAST_HISTORY_QOS;
  history.depth = depth;
  // Fast DDS caps KEEP_LAST depth at max_samples_per_instance (default 400) with only a log
  // warning; raise the limits with the depth.
  limits.max_samples_per_instance = std::max(limits.max_samples_per_instance, depth);
  if (limits.max_samples > 0) {
    limits.max_samples = std::max(limits.max_samples, depth * std::max(1, limits.max_instances));
  }
}
}  // namespace

fdds::DataWriterQos writer_qos(TopicKind kind, const DdsConfig& cfg) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.reliability().max_blocking_time = millis(cfg.write_block_timeout_ms);
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.reliable_writer_qos().times.heartbeatPeriod = millis(cfg.heartbeat_period_ms);
  // Unbounded sequences grow their preallocated payloads on demand (DESIGN.md §8).
  q.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  switch (kind) {
    case TopicKind::kExperience:
      keep_all_bounded(q.history(), q.resource_limits(), cfg.experience_writer_depth);
      break;
    case TopicKind::kDepthFrame:
      keep_last(q.history(), q.resource_limits(), cfg.depth_writer_depth);
      break;
    case TopicKind::kWeights:
      keep_last(q.history(), q.resource_limits(), 1);
      q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      // MB-sized blobs are fragmented; an asynchronous writer sends them from its own
      // thread so the learner's write() returns at once.
      q.publish_mode().kind = fdds::ASYNCHRONOUS_PUBLISH_MODE;
      break;
    case TopicKind::kEpisodeEnd:
      keep_all_bounded(q.history(), q.resource_limits(), kEpisodeEndDepth);
      break;
    case TopicKind::kActorStatus:
      keep_last(q.history(), q.resource_limits(), 1);
      break;
    case TopicKind::kControl:
      keep_last(q.history(), q.resource_limits(), 1);
      q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      break;
  }
  return q;
}

fdds::DataReaderQos reader_qos(TopicKind kind, const DdsConfig& cfg) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  switch (kind) {
    case TopicKind::kExperience:
      keep_all_bounded(q.history(), q.resource_limits(), cfg.experience_reader_depth);
      break;
    case TopicKind::kDepthFrame:
      keep_last(q.history(), q.resource_limits(), cfg.depth_reader_depth);
      break;
    case TopicKind::kWeights:
      keep_last(q.history(), q.resource_limits(), 1);
      q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      break;
    case TopicKind::kEpisodeEnd:
      keep_all_bounded(q.history(), q.resource_limits(), kEpisodeEndDepth * 4);
      break;
    case TopicKind::kActorStatus:
      // One instance per actor (the key): allow far more actors than the default 10.
      keep_last(q.history(), q.resource_limits(), 1);
      q.resource_limits().max_instances = kMaxActors;
      q.resource_limits().max_samples = kMaxActors;
      q.resource_limits().max_samples_per_instance = 1;
      break;
    case TopicKind::kControl:
      keep_last(q.history(), q.resource_limits(), 1);
      q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      break;
  }
  return q;
}

}  // namespace navrl::dds
