#pragma once
// The recorded samples of an experience log (navrl record) in recorded order, for
// `navrl learner --from-log`: chunks, episode ends and depth frames to train on without
// actors, and the recorded policy weights to compare the learner's own against.

#include <cstdint>
#include <deque>
#include <map>
#include <string>

#include "depth_framePubSubTypes.h"
#include "episode_endPubSubTypes.h"
#include "experience_chunkPubSubTypes.h"
#include "util/hash.h"

namespace navrl::learner {

class LogFeed {
 public:
  // Loads every experience chunk, episode end, depth frame and policy weights message of
  // the log (malformed samples are counted and skipped). Throws log::LogError.
  explicit LogFeed(const std::string& path);

  const std::string& run_id() const { return run_id_; }
  std::deque<msg::ExperienceChunk>& chunks() { return chunks_; }
  std::deque<msg::EpisodeEnd>& episodes() { return episodes_; }
  std::deque<msg::DepthFrame>& frames() { return frames_; }
  // SHA-256 of the recorded policy blob of `version`, or nullptr if the log has none.
  const Sha256* policy_sha(std::uint64_t version) const;
  std::uint64_t malformed() const { return malformed_; }

 private:
  std::string run_id_;
  std::deque<msg::ExperienceChunk> chunks_;
  std::deque<msg::EpisodeEnd> episodes_;
  std::deque<msg::DepthFrame> frames_;
  std::map<std::uint64_t, Sha256> policy_;
  std::uint64_t malformed_ = 0;
};

}  // namespace navrl::learner
