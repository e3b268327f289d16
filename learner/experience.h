#pragma once
// From DDS samples to PPO batches: the gate every experience chunk passes (right run, well
// formed, expected shape, policy/encoder versions allowed by the mode) and the conversion
// of accepted chunks into flattened transitions with GAE. A rejected chunk is counted by
// reason and dropped, never fatal (STYLE.md §4).

#include <cstdint>
#include <map>
#include <string>

#include "config/config.h"
#include "experience_chunk.h"
#include "learner/ppo.h"

namespace navrl::learner {

class ChunkGate {
 public:
  ChunkGate(std::string run_id, const PpoConfig& ppo) : run_id_(std::move(run_id)), ppo_(ppo) {}

  // "" when the chunk may enter the current iteration; else the drop reason (a short
  // category: wrong_run, malformed, shape, future_version, stale_policy, stale_encoder).
  // The reason is counted; last_detail() has the full message.
  std::string admit(const msg::ExperienceChunk& c, std::uint64_t policy_version,
                    std::uint64_t encoder_version);

  const std::map<std::string, std::uint64_t>& dropped() const { return dropped_; }
  std::uint64_t dropped_total() const;
  const std::string& last_detail() const { return detail_; }

 private:
  std::string drop(const std::string& reason, std::string detail);
  std::string run_id_;
  PpoConfig ppo_;
  std::map<std::string, std::uint64_t> dropped_;
  std::string detail_;
};

// Appends the chunk's T*B transitions to `batch` (advantages and returns by GAE).
void append_chunk(const msg::ExperienceChunk& c, const PpoConfig& ppo, PpoBatch& batch);

}  // namespace navrl::learner
