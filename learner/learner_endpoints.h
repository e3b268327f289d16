#pragma once
// The learner's DDS input and output (DESIGN.md §1, §8): it reads experience chunks, depth
// frames, episode ends and actor heartbeats; it publishes weights and control. Weights and
// control must arrive (actors wait for them), so each write is checked, retried and a
// failure reported.

#include <cstdint>
#include <string>
#include <vector>

#include "actor_statusPubSubTypes.h"
#include "controlPubSubTypes.h"
#include "dds/endpoint.h"
#include "depth_framePubSubTypes.h"
#include "episode_endPubSubTypes.h"
#include "experience_chunkPubSubTypes.h"
#include "weightsPubSubTypes.h"

namespace navrl::learner {

struct LearnerEndpoints {
  explicit LearnerEndpoints(dds::Participant& p);

  dds::Reader<msg::ExperienceChunkPubSubType> experience;
  dds::Reader<msg::DepthFramePubSubType> depth;
  dds::Reader<msg::EpisodeEndPubSubType> episode_end;
  dds::Reader<msg::ActorStatusPubSubType> status;
  dds::Writer<msg::WeightsPubSubType> weights;
  dds::Writer<msg::ControlPubSubType> control;
};

// What a control sample says besides its command.
struct ControlState {
  int curriculum_level = 0;
  std::uint32_t sync_chunks = 0;     // sync: chunks each actor sends per policy version
  std::uint64_t policy_version = 0;  // sync actors act with this version's weights only
  float review_fraction = 0.f;       // episodes from a random lower level (mixed sampling)
};

// Publishes the learner's weights and control on `io` for `run_id`.
class Broadcaster {
 public:
  Broadcaster(LearnerEndpoints& io, std::string run_id) : io_(io), run_id_(std::move(run_id)) {}

  void weights(msg::WeightsKind kind, std::uint64_t version, const std::string& architecture,
               const std::vector<std::uint8_t>& blob);
  // Sequence numbers rise with the wall clock in microseconds, so a restarted learner's
  // control supersedes its predecessor's at the actors.
  void control(msg::ControlCommand command, const ControlState& state);
  std::uint32_t sent_sync_chunks() const { return sent_sync_chunks_; }

 private:
  template <class W, class M>
  void write_checked(W& writer, const M& m, const char* what);
  LearnerEndpoints& io_;
  std::string run_id_;
  std::uint64_t control_seq_ = 0;
  std::uint32_t sent_sync_chunks_ = 0;
};

}  // namespace navrl::learner
