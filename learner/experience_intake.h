#pragma once
// The learner's input (DESIGN.md §1): experience chunks, episode ends, depth frames and
// heartbeats from the DDS readers, or the same samples from a recorded log (--from-log),
// through the gates (learner/experience.h) into the iteration being assembled
// (learner/iteration_assembler.h); heartbeats go to the actor registry. Async mode hands
// episode ends and depth frames to the training state at once; sync mode holds them and
// settles them at the update. DDS and logged samples take the same path.

#include <chrono>
#include <cstdint>
#include <functional>

#include "config/config.h"
#include "learner/actor_registry.h"
#include "learner/experience.h"
#include "learner/iteration_assembler.h"
#include "learner/learner_endpoints.h"
#include "learner/log_feed.h"
#include "learner/training_state.h"

namespace navrl::learner {

class ExperienceIntake {
 public:
  using Clock = std::chrono::steady_clock;

  // `feed` may be null (DDS); `io`, `feed` and `state` must outlive the intake.
  ExperienceIntake(const Config& cfg, LearnerEndpoints& io, LogFeed* feed, TrainingState& state);

  // One round of input: up to 100 ms of waiting for DDS samples, or the log's samples up
  // to the state's policy version. Chunks are taken only while the iteration wants more;
  // the rest wait in the reader (and face the version check again then).
  void poll();
  // Heartbeats only, for `wait` (a restarted learner looks for actors that kept running).
  void poll_heartbeats(std::chrono::milliseconds wait);
  // The end of a run: heartbeats until every actor alive has said STOPPING (or fallen
  // silent) or `wait` has passed, after a signal too; `repeat` runs every second while some
  // are left (the learner says STOP again: one sample can miss a loaded actor before the
  // learner's participant is gone). Returns the actors still alive.
  std::size_t await_stops(std::chrono::milliseconds wait, const std::function<void()>& repeat);

  // The iteration can be updated on (assembler's rule, with the actors alive).
  bool full(std::uint32_t sync_chunks) const;
  // From a log: nothing left to fill an iteration with.
  bool exhausted() const { return feed_ && feed_->exhausted() && !full(0); }
  // From a log in sync mode: why it cannot go on although chunks are left (all of them
  // newer than the current version), or "".
  std::string log_gap() const;
  // Sync: waits (at most 2 s) until every record the pending chunks announce has arrived,
  // then applies the settled ones to the state in their settled order.
  void settle();
  IterationAssembler::Iteration take() { return assembler_.take(); }

  const IterationAssembler& assembler() const { return assembler_; }
  const ActorRegistry& actors() const { return actors_; }
  const RecordGate& records() const { return records_; }
  // The last accepted chunk (or mark_progress(): the last broadcast).
  Clock::time_point last_progress() const { return last_progress_; }
  void mark_progress() { last_progress_ = Clock::now(); }

 private:
  void drain_status();
  void drain_episodes();
  void drain_depth();
  void accept_episode(msg::EpisodeEnd& e);
  void accept_frame(msg::DepthFrame& f);
  void accept_chunk(msg::ExperienceChunkV2& c);

  const Config& cfg_;
  bool sync_;
  LearnerEndpoints& io_;
  LogFeed* feed_;
  TrainingState& state_;
  dds::ReaderWaitSet waitset_;
  RecordGate records_;
  IterationAssembler assembler_;
  ActorRegistry actors_;
  Clock::time_point last_progress_ = Clock::now();
};

}  // namespace navrl::learner
