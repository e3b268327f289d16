#pragma once
// From accepted experience to one PPO iteration (DESIGN.md §1, §7).
//
// Chunks pass the gate (learner/experience.h) into the pending iteration. It is full in
// async mode once it holds steps_per_iteration transitions (later chunks wait in the DDS
// reader for the next one); in sync mode once every actor alive has delivered the chunks
// per version the learner asked for (Control.sync_chunks), so no chunk is left out
// depending on arrival order.
//
// Sync settlement: episode ends and depth frames are held, not applied on arrival, and
// settled at the update: once every record the pending chunks announce (an episode end per
// terminated or truncated transition, their depth_frames count) has arrived, the held
// records of the iteration's version and older are released in (version, actor, index)
// order. Metrics, curriculum and reservoir then do not depend on arrival timing, which is
// what makes a sync run reproducible (and `learner --from-log` bit-exact). DDS-free.

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "config/config.h"
#include "depth_frame.h"
#include "episode_end.h"
#include "experience_chunk.h"
#include "learner/experience.h"

namespace navrl::learner {

class IterationAssembler {
 public:
  using Clock = std::chrono::steady_clock;

  // rnn_units: the policy's GRU size (ChunkGate).
  IterationAssembler(const std::string& run_id, const PpoConfig& ppo, int rnn_units = 0,
                     bool symmetric = false);

  // Through the gate into the pending iteration: "" when accepted, else the drop reason
  // (counted by the gate; gate().last_detail() has the message).
  std::string add_chunk(msg::ExperienceChunkV2& c, std::uint64_t policy_version,
                        std::uint64_t encoder_version);
  // Async: below steps_per_iteration (more chunks may enter). Sync: always.
  bool wants_more() const;
  // Async: steps_per_iteration reached. Sync: every actor of `alive`, and every actor with
  // a pending chunk, has delivered `sync_chunks` chunks; `from_log`: any chunk (the log
  // feed delivers a version's chunks at once).
  bool full(const std::vector<std::uint32_t>& alive, std::uint32_t sync_chunks,
            bool from_log) const;

  // Sync mode: a record waits here for settle().
  void hold(msg::EpisodeEnd e) { held_episodes_.push_back(std::move(e)); }
  void hold(msg::DepthFrame f) { held_frames_.push_back(std::move(f)); }
  // Every episode end and depth frame that the pending chunks announce has arrived.
  bool records_complete() const;
  struct Settled {
    std::vector<msg::EpisodeEnd> episodes;
    std::vector<msg::DepthFrame> frames;
  };
  // The held records of the pending chunks' version and older, in (version, actor, index)
  // order, removed from the hold; newer ones wait for their iteration.
  Settled settle();

  struct Iteration {
    std::vector<msg::ExperienceChunkV2> chunks;  // sync: (actor, sequence) order
    double mean_policy_lag = 0;                  // [versions]
  };
  // The pending chunks; starts a new iteration.
  Iteration take();

  bool empty() const { return pending_.empty(); }
  std::uint64_t steps() const { return steps_; }
  Clock::time_point first_chunk() const { return first_chunk_; }
  const ChunkGate& gate() const { return gate_; }

 private:
  std::uint64_t version() const;  // the newest policy version among the pending chunks
  bool sync_;
  std::uint64_t target_steps_;
  ChunkGate gate_;
  std::vector<msg::ExperienceChunkV2> pending_;
  std::uint64_t steps_ = 0;
  double lag_sum_ = 0;
  Clock::time_point first_chunk_{};
  std::vector<msg::EpisodeEnd> held_episodes_;
  std::vector<msg::DepthFrame> held_frames_;
};

}  // namespace navrl::learner
