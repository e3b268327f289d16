#pragma once
// The recorded samples of an experience log (navrl record) in recorded order, for
// `navrl learner --from-log`: chunks, episode ends and depth frames to train on without
// actors, and the recorded policy weights to compare the learner's own against.

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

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
  std::size_t chunks() const { return chunks_.size(); }
  std::size_t episodes() const { return episodes_.size(); }
  std::size_t frames() const { return frames_.size(); }
  std::uint64_t malformed() const { return malformed_; }

  // Where delivered samples go: the learner's own admission (the same as for DDS samples).
  struct Sink {
    std::function<void(msg::EpisodeEnd&)> episode;
    std::function<void(msg::DepthFrame&)> frame;
    std::function<void(msg::ExperienceChunkV2&)> chunk;
    std::function<bool()> wants_more;  // async: the iteration takes more chunks
  };
  // What the actors sent up to the learner's policy `version`, as recorded: records
  // (episode ends, depth frames) of the versions acted so far first, then chunks. Sync
  // takes every recorded chunk of those versions (the recorded learner waited for exactly
  // those); async takes chunks in recorded order while sink.wants_more(). Chunks and
  // records of a version arrive after that version's weights, so the scan stops a few
  // versions ahead.
  void deliver(std::uint64_t version, bool sync, const Sink& sink);
  bool exhausted() const { return chunks_.empty(); }
  // The oldest policy version among the chunks left (0 when none is left). In sync mode a
  // log whose next chunks are all newer than the learner's version cannot go on: the
  // recording missed the chunks in between.
  std::uint64_t oldest_chunk_version() const;

  // The learner's policy blob of `version` (after `iteration`) against the recorded one,
  // if the log has it; the first divergence is logged.
  void compare(std::uint64_t version, std::uint64_t iteration,
               const std::vector<std::uint8_t>& blob);
  std::uint64_t compared() const { return compared_; }
  std::uint64_t matched() const { return matched_; }
  std::uint64_t first_divergence() const { return first_divergence_; }  // 0: none

 private:
  std::string run_id_;
  std::deque<msg::ExperienceChunkV2> chunks_;
  std::deque<msg::EpisodeEnd> episodes_;
  std::deque<msg::DepthFrame> frames_;
  std::map<std::uint64_t, Sha256> policy_;
  std::uint64_t malformed_ = 0;
  std::uint64_t compared_ = 0, matched_ = 0, first_divergence_ = 0;
};

}  // namespace navrl::learner
