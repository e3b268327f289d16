#pragma once
// From DDS samples to PPO batches: the gates every experience chunk (right run, well
// formed, expected shape, policy/encoder versions allowed by the mode), episode end and
// depth frame passes, and the conversion of accepted chunks into flattened transitions
// with GAE. A rejected sample is counted by reason and dropped, never fatal (STYLE.md §4).

#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>

#include "config/config.h"
#include "depth_frame.h"
#include "episode_end.h"
#include "experience_chunk.h"
#include "learner/ppo.h"

namespace navrl::learner {

class ChunkGate {
 public:
  // rnn_units: the policy's GRU size (0: MLP); chunks must carry a state of that size.
  // symmetric: policy.symmetric (chunks carry the mirror images, as with ppo.mirror_coef).
  ChunkGate(std::string run_id, const PpoConfig& ppo, int rnn_units = 0, bool symmetric = false)
      : run_id_(std::move(run_id)),
        ppo_(ppo),
        rnn_units_(rnn_units),
        mirror_layout_(ppo.mirror_coef > 0 || symmetric) {}

  // "" when the chunk may enter the current iteration; else the drop reason (a short
  // category: wrong_run, malformed, shape, future_version, stale_policy, stale_encoder).
  // The reason is counted; last_detail() has the full message.
  std::string admit(const msg::ExperienceChunkV2& c, std::uint64_t policy_version,
                    std::uint64_t encoder_version);

  const std::map<std::string, std::uint64_t>& dropped() const { return dropped_; }
  std::uint64_t dropped_total() const;
  const std::string& last_detail() const { return detail_; }

 private:
  std::string drop(const std::string& reason, std::string detail);
  std::string run_id_;
  PpoConfig ppo_;
  int rnn_units_ = 0;
  bool mirror_layout_ = false;  // chunks of [s | z | z_m] rows
  std::map<std::string, std::uint64_t> dropped_;
  std::string detail_;
};

// Episode ends and depth frames: of this run, a known outcome and consistent fields
// (messages::check_episode_end; an unknown outcome is never read as a timeout, the thesis'
// success), a well-formed frame of the camera's size. A refused record is counted and
// logged (the first few, then every 1000th, so a flood cannot flood the log).
class RecordGate {
 public:
  RecordGate(std::string run_id, int width, int height, std::ostream& log)
      : run_id_(std::move(run_id)), width_(width), height_(height), log_(log) {}
  bool admit(const msg::EpisodeEnd& e);
  bool admit(const msg::DepthFrame& f);
  std::uint64_t dropped_episode_ends() const { return dropped_episodes_; }
  std::uint64_t dropped_depth_frames() const { return dropped_frames_; }

 private:
  std::string run_id_;
  int width_, height_;
  std::ostream& log_;
  std::uint64_t dropped_episodes_ = 0, dropped_frames_ = 0;
};

// Appends the chunk's T*B transitions to `batch` (advantages and returns by GAE). A chunk
// with rnn_units > 0 is appended as B sequences of T rows (PpoBatch's recurrent layout),
// with its start states and the reset flags its episode ends imply.
void append_chunk(const msg::ExperienceChunkV2& c, const PpoConfig& ppo, PpoBatch& batch);

}  // namespace navrl::learner
