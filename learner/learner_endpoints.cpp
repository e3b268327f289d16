#include "learner/learner_endpoints.h"

#include <chrono>
#include <iostream>
#include <sstream>

#include "messages/weights_codec.h"
#include "util/clock.h"

namespace navrl::learner {

using dds::TopicKind;

namespace {

messages::LearnerIdentity identity_of(dds::Participant& p) {
  std::ostringstream guid;
  guid << p.get().guid();
  const auto epoch_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::system_clock::now().time_since_epoch());
  return {guid.str(), static_cast<std::uint64_t>(epoch_ns.count())};
}

// More than a few other learners is a flood of made-up identities: counted, not each logged.
constexpr std::size_t kLoggedOthers = 8;

const char* command_name(msg::ControlCommand c) {
  switch (c) {
    case msg::RUN:
      return "RUN";
    case msg::PAUSE:
      return "PAUSE";
    case msg::STOP:
      return "STOP";
  }
  return "unknown";
}

}  // namespace

LearnerEndpoints::LearnerEndpoints(dds::Participant& p)
    : identity(identity_of(p)),
      experience(p, TopicKind::kExperience),
      depth(p, TopicKind::kDepthFrame),
      episode_end(p, TopicKind::kEpisodeEnd),
      status(p, TopicKind::kActorStatus),
      weights(p, TopicKind::kWeights),
      control(p, TopicKind::kControl),
      control_in(p, TopicKind::kControl) {}

template <class W, class M>
void Broadcaster::write_checked(W& writer, const M& m, const char* what) {
  for (int attempt = 1; attempt <= 3; ++attempt) {
    if (writer.write(m)) return;
    std::cerr << "learner: writing " << what << " failed (" << writer.last_error() << "), attempt "
              << attempt << "/3\n";
  }
}

void Broadcaster::weights(msg::WeightsKind kind, std::uint64_t version,
                          const std::string& architecture, const std::vector<std::uint8_t>& blob) {
  write_checked(io_.weights,
                messages::make_weights(run_id_, kind, version, architecture, blob, io_.identity),
                kind == msg::POLICY ? "policy weights" : "encoder weights");
}

void Broadcaster::control(msg::ControlCommand command, const ControlState& state) {
  msg::Control c;
  c.run_id(run_id_);
  c.sequence_number(++control_seq_);
  messages::set_learner(c, io_.identity);
  c.stamp_ns(steady_ns());
  c.command(command);
  c.curriculum_level(static_cast<std::uint32_t>(state.curriculum_level));
  c.target_actor(-1);
  c.sync_chunks(state.sync_chunks);
  c.policy_version(state.policy_version);
  c.review_fraction(state.review_fraction);
  sent_sync_chunks_ = c.sync_chunks();
  write_checked(io_.control, c, "control");
}

void OtherLearnerWatch::poll() {
  msg::Control c;
  while (io_.control_in.take(c)) {
    const messages::LearnerIdentity from = messages::learner_of(c);
    if (from == self_.identity()) {
      // Its own samples come back; a number beyond the last it sent is someone else's.
      if (c.sequence_number() <= self_.sent_control_seq() || impostor_) continue;
      impostor_ = true;
      log_ << "learner: a control sample in this learner's name on run '" << c.run_id() << "' ("
           << command_name(c.command()) << ", sequence " << c.sequence_number()
           << "; this learner sent " << self_.sent_control_seq()
           << "): another participant uses its identity. Actors refuse numbers far ahead of "
              "the last they accepted; DDS Security (dds.security) keeps such participants "
              "out\n";
      continue;
    }
    if (!others_.insert(from).second || others_.size() > kLoggedOthers) continue;
    log_ << "learner: another learner (" << messages::describe(from) << ") publishes on run '"
         << c.run_id() << "' (" << command_name(c.command()) << ", sequence " << c.sequence_number()
         << "); this learner is " << messages::describe(self_.identity())
         << ". Actors follow the learner they heard first and refuse the other's control and "
            "weights: stop one of the two, or give it another run.run_id\n";
  }
}

}  // namespace navrl::learner
