#pragma once
// The six navrl topics, their run-id-prefixed names and their QoS (DESIGN.md §8). The QoS
// lives here, in code, so every transport profile gets the same delivery contract; the XML
// profiles in deploy/dds/ choose only transports and discovery.

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <string>

#include "config/config.h"

namespace navrl::dds {

enum class TopicKind { kExperience, kDepthFrame, kWeights, kEpisodeEnd, kActorStatus, kControl };

inline constexpr TopicKind kAllTopics[] = {TopicKind::kExperience,  TopicKind::kDepthFrame,
                                           TopicKind::kWeights,     TopicKind::kEpisodeEnd,
                                           TopicKind::kActorStatus, TopicKind::kControl};

// "experience", "depth", "weights", "episode_end", "actor_status", "control".
const char* topic_suffix(TopicKind kind);
// "navrl/<run_id>/<suffix>": runs with different ids never see each other's samples.
std::string topic_name(const std::string& run_id, TopicKind kind);

// Writer and reader QoS of DESIGN.md §8:
//   experience   RELIABLE, VOLATILE, KEEP_ALL bounded by experience_writer_depth (a full
//                writer blocks up to write_block_timeout_ms instead of silently dropping an
//                unacknowledged chunk, which KEEP_LAST would do), reader KEEP_ALL bounded by
//                experience_reader_depth (backpressure, no loss).
//   depth        RELIABLE, VOLATILE, KEEP_LAST depth_*_depth (frames are samples; dropping
//                the oldest under load is fine and keeps experience flowing).
//   weights      RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per kind, asynchronous writer.
//   episode_end  RELIABLE, VOLATILE, KEEP_ALL bounded (256).
//   actor_status RELIABLE, VOLATILE, KEEP_LAST 1 per actor.
//   control      RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 (readers 16: all writers share the
//                one instance, and another writer's sample must not replace the learner's).
eprosima::fastdds::dds::DataWriterQos writer_qos(TopicKind kind, const DdsConfig& cfg);
eprosima::fastdds::dds::DataReaderQos reader_qos(TopicKind kind, const DdsConfig& cfg);

}  // namespace navrl::dds
