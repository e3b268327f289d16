#pragma once
// The learner's DDS input and output (DESIGN.md §1, §8): it reads experience chunks, depth
// frames, episode ends and actor heartbeats; it publishes weights and control. Weights and
// control must arrive (actors wait for them), so each write is checked, retried and a
// failure reported. Every weights and control sample names this learner (its identity:
// participant GUID and start epoch), and the control topic is read back to notice another
// learner on the same run id.

#include <cstdint>
#include <iosfwd>
#include <set>
#include <string>
#include <vector>

#include "actor_statusPubSubTypes.h"
#include "controlPubSubTypes.h"
#include "dds/endpoint.h"
#include "depth_framePubSubTypes.h"
#include "episode_endPubSubTypes.h"
#include "experience_chunkPubSubTypes.h"
#include "messages/learner_identity.h"
#include "weightsPubSubTypes.h"

namespace navrl::learner {

struct LearnerEndpoints {
  explicit LearnerEndpoints(dds::Participant& p);

  // This learner on the wire: the participant's GUID and the time these endpoints were made
  // (once per learner process, so a restarted or resumed learner is a new identity).
  messages::LearnerIdentity identity;
  dds::Reader<msg::ExperienceChunkV2PubSubType> experience;
  dds::Reader<msg::DepthFramePubSubType> depth;
  dds::Reader<msg::EpisodeEndPubSubType> episode_end;
  dds::Reader<msg::ActorStatusPubSubType> status;
  dds::Writer<msg::WeightsPubSubType> weights;
  dds::Writer<msg::ControlPubSubType> control;
  dds::Reader<msg::ControlPubSubType> control_in;  // the control topic read back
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
  // Sequence numbers count this learner's control messages from 1; the identity on each
  // sample tells the actors whose numbering it is.
  void control(msg::ControlCommand command, const ControlState& state);
  std::uint32_t sent_sync_chunks() const { return sent_sync_chunks_; }
  std::uint64_t sent_control_seq() const { return control_seq_; }
  const messages::LearnerIdentity& identity() const { return io_.identity; }

 private:
  template <class W, class M>
  void write_checked(W& writer, const M& m, const char* what);
  LearnerEndpoints& io_;
  std::string run_id_;
  std::uint64_t control_seq_ = 0;
  std::uint32_t sent_sync_chunks_ = 0;
};

// Other learners on this run (issue #15), from the control topic read back. A sample that
// names another learner is a second learner on the same run id: the actors follow the one
// they heard first and refuse the other's samples (actors/learner_follower.h). One that
// names this learner with a sequence number it never sent is another participant using its
// identity. Each is logged once and counted (status line, summary.json).
class OtherLearnerWatch {
 public:
  // `io` and `self` must outlive the watch.
  OtherLearnerWatch(LearnerEndpoints& io, const Broadcaster& self, std::ostream& log)
      : io_(io), self_(self), log_(log) {}
  // Takes the control samples that arrived since the last call.
  void poll();
  // Other learners seen so far (one using this learner's identity counts as one).
  std::size_t count() const { return others_.size() + (impostor_ ? 1 : 0); }

 private:
  LearnerEndpoints& io_;
  const Broadcaster& self_;
  std::ostream& log_;
  std::set<messages::LearnerIdentity> others_;
  bool impostor_ = false;
};

}  // namespace navrl::learner
