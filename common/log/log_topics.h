#pragma once
// The navrl topics as the experience-log tools name and type them: the names users type
// (--topics experience,depth,...), and a dispatch from a topic to its message type.
// Shared by navrl record, navrl replay and navrl log.

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "actor_statusPubSubTypes.h"
#include "controlPubSubTypes.h"
#include "dds/topics.h"
#include "depth_framePubSubTypes.h"
#include "episode_endPubSubTypes.h"
#include "experience_chunkPubSubTypes.h"
#include "weightsPubSubTypes.h"

namespace navrl::log {

// The topic names users type: experience, depth, weights, episode_end, status, control.
inline std::string user_name(dds::TopicKind k) {
  return k == dds::TopicKind::kActorStatus ? "status" : dds::topic_suffix(k);
}

inline dds::TopicKind kind_of(const std::string& name) {
  for (dds::TopicKind k : dds::kAllTopics) {
    if (name == user_name(k) || name == dds::topic_suffix(k)) return k;
  }
  throw std::invalid_argument("unknown topic '" + name +
                              "'; expected experience, depth, weights, episode_end, status or "
                              "control");
}

inline std::set<std::string> suffixes_of(const std::vector<std::string>& names) {
  std::set<std::string> out;
  for (const std::string& n : names) out.insert(dds::topic_suffix(kind_of(n)));
  return out;
}

// Calls f.template operator()<PubSubType>() for the type of `kind`.
template <class F>
void with_type(dds::TopicKind kind, F&& f) {
  switch (kind) {
    case dds::TopicKind::kExperience:
      return f(msg::ExperienceChunkV2PubSubType{});
    case dds::TopicKind::kDepthFrame:
      return f(msg::DepthFramePubSubType{});
    case dds::TopicKind::kWeights:
      return f(msg::WeightsPubSubType{});
    case dds::TopicKind::kEpisodeEnd:
      return f(msg::EpisodeEndPubSubType{});
    case dds::TopicKind::kActorStatus:
      return f(msg::ActorStatusPubSubType{});
    case dds::TopicKind::kControl:
      return f(msg::ControlPubSubType{});
  }
}

// The IDL type navrl now uses on `kind`'s topic, e.g. navrl::msg::ExperienceChunkV2.
inline std::string type_name_of(dds::TopicKind kind) {
  std::string name;
  with_type(kind, [&](auto type) { name = type.getName(); });
  return name;
}

// Throws std::invalid_argument when a log recorded `topic` with another type than navrl
// now uses for it (a log of an older type version, idl/README.md): its samples would not
// decode. `what` names the log in the message.
inline void check_recorded_type(const std::string& what, const std::string& topic,
                                const std::string& recorded_type, dds::TopicKind kind) {
  const std::string now = type_name_of(kind);
  if (recorded_type == now) return;
  throw std::invalid_argument(what + ": topic " + topic + " holds '" + recorded_type +
                              "' samples, but navrl now reads '" + now +
                              "' on it (the type changed: idl/README.md); record the log again "
                              "with this version, or read it with the version that wrote it");
}

// "navrl/<run_id>/<suffix>" -> run_id.
inline std::string run_id_of(const std::string& topic_name) {
  const auto a = topic_name.find('/'), b = topic_name.rfind('/');
  if (a == std::string::npos || a == b) return "";
  return topic_name.substr(a + 1, b - a - 1);
}

}  // namespace navrl::log
