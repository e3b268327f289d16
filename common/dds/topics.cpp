#include "dds/topics.h"

#include <algorithm>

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
// Control has one instance that every writer on the topic shares (a second learner, a
// replay, a stray publisher): readers keep this many samples so that one writer's cannot
// replace another's before it is taken; they order them by sequence number per learner.
constexpr int kControlReaderDepth = 16;

eprosima::fastrtps::Duration_t millis(int ms) {
  return eprosima::fastrtps::Duration_t(ms / 1000, (ms % 1000) * 1000000u);
}

// What a topic's endpoints keep: the delivery contract of DESIGN.md §8, one row per topic,
// shared by writers and readers (they differ only in depths).
struct Contract {
  bool keep_all;  // KEEP_ALL bounded by depth (backpressure) vs KEEP_LAST depth
  int depth;
  bool transient_local;  // late joiners receive the newest samples
  int instances = 1;     // keyed topics: how many instances to make room for
};

Contract contract(TopicKind kind, const DdsConfig& cfg, bool writer) {
  switch (kind) {
    case TopicKind::kExperience:
      return {true, writer ? cfg.experience_writer_depth : cfg.experience_reader_depth, false};
    case TopicKind::kDepthFrame:
      return {false, writer ? cfg.depth_writer_depth : cfg.depth_reader_depth, false};
    case TopicKind::kWeights:
      return {false, 1, true, 2};  // keyed by kind: policy, encoder
    case TopicKind::kEpisodeEnd:
      return {true, writer ? kEpisodeEndDepth : kEpisodeEndDepth * 4, false};
    case TopicKind::kActorStatus:
      // Keyed by actor: an actor's writer has one instance, but navrl replay republishes
      // every actor's heartbeats through one writer; readers keep one per actor.
      return {false, 1, false, kMaxActors};
    case TopicKind::kControl:
      return {false, writer ? 1 : kControlReaderDepth, true};
  }
  return {false, 1, false};
}

// DataWriterQos and DataReaderQos share these policies' accessors.
template <class Qos>
void apply(Qos& q, const Contract& c) {
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind =
      c.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  // Unbounded sequences grow their preallocated payloads on demand (DESIGN.md §8).
  q.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  auto& limits = q.resource_limits();
  if (c.keep_all) {
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    limits.max_samples = c.depth * c.instances;
    limits.max_instances = c.instances;
    limits.max_samples_per_instance = c.depth;
    limits.allocated_samples = std::min(c.depth, 16);
  } else {
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = c.depth;
    // Fast DDS caps KEEP_LAST depth at max_samples_per_instance (default 400) with only a
    // log warning, and keyed topics at max_instances (default 10): size both explicitly.
    // Keyed topics get one spare instance: Fast DDS 2.9 sizes a KEEP_LAST writer history at
    // depth x max_instances and, once it is full, first drops the oldest sample of any
    // instance, only then the instance's own. With every instance at depth, each new policy
    // pushed the encoder out of the weights history and late joiners never got it.
    const int instances = c.instances > 1 ? c.instances + 1 : c.instances;
    limits.max_instances = instances;
    limits.max_samples_per_instance = c.depth;
    limits.max_samples = c.depth * instances;
    limits.allocated_samples = std::min(c.depth * instances, 16);
  }
}
}  // namespace

fdds::DataWriterQos writer_qos(TopicKind kind, const DdsConfig& cfg) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  apply(q, contract(kind, cfg, /*writer=*/true));
  q.reliability().max_blocking_time = millis(cfg.write_block_timeout_ms);
  q.reliable_writer_qos().times.heartbeatPeriod = millis(cfg.heartbeat_period_ms);
  if (kind == TopicKind::kWeights) {
    // MB-sized blobs are fragmented; an asynchronous writer sends them from its own thread
    // so the learner's write() returns at once.
    q.publish_mode().kind = fdds::ASYNCHRONOUS_PUBLISH_MODE;
  }
  return q;
}

fdds::DataReaderQos reader_qos(TopicKind kind, const DdsConfig& cfg) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  apply(q, contract(kind, cfg, /*writer=*/false));
  return q;
}

}  // namespace navrl::dds
