#include "learner/learner_endpoints.h"

#include <algorithm>
#include <chrono>
#include <iostream>

#include "messages/weights_codec.h"
#include "util/clock.h"

namespace navrl::learner {

using dds::TopicKind;

LearnerEndpoints::LearnerEndpoints(dds::Participant& p)
    : experience(p, TopicKind::kExperience),
      depth(p, TopicKind::kDepthFrame),
      episode_end(p, TopicKind::kEpisodeEnd),
      status(p, TopicKind::kActorStatus),
      weights(p, TopicKind::kWeights),
      control(p, TopicKind::kControl) {}

namespace {

std::uint64_t wall_us() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

}  // namespace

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
  write_checked(io_.weights, messages::make_weights(run_id_, kind, version, architecture, blob),
                kind == msg::POLICY ? "policy weights" : "encoder weights");
}

void Broadcaster::control(msg::ControlCommand command, const ControlState& state) {
  msg::Control c;
  c.run_id(run_id_);
  c.sequence_number(std::max(control_seq_ + 1, wall_us()));
  control_seq_ = c.sequence_number();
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

}  // namespace navrl::learner
