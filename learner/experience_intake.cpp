#include "learner/experience_intake.h"

#include <iostream>

#include "util/stop.h"

namespace navrl::learner {

ExperienceIntake::ExperienceIntake(const Config& cfg, LearnerEndpoints& io, LogFeed* feed,
                                   TrainingState& state)
    : cfg_(cfg),
      sync_(cfg.ppo.mode == "sync"),
      io_(io),
      feed_(feed),
      state_(state),
      records_(cfg.run.run_id, cfg.sim.camera_width, cfg.sim.camera_height, std::cerr),
      assembler_(cfg.run.run_id, cfg.ppo, cfg.policy.hidden_units(), cfg.policy.symmetric),
      actors_(cfg.learner.actor_timeout_s, std::cerr) {
  for (dds::ReaderBase* r : std::initializer_list<dds::ReaderBase*>{
           &io_.experience, &io_.episode_end, &io_.status, &io_.depth}) {
    waitset_.add(*r);
  }
}

void ExperienceIntake::poll() {
  if (feed_) {
    feed_->deliver(state_.policy_version(), sync_,
                   {[this](msg::EpisodeEnd& e) { accept_episode(e); },
                    [this](msg::DepthFrame& f) { accept_frame(f); },
                    [this](msg::ExperienceChunkV2& c) { accept_chunk(c); },
                    [this] { return assembler_.wants_more(); }});
    return;
  }
  waitset_.wait(std::chrono::milliseconds(100));
  drain_status();
  drain_episodes();
  drain_depth();
  msg::ExperienceChunkV2 c;
  while (assembler_.wants_more() && io_.experience.take(c)) accept_chunk(c);
}

void ExperienceIntake::poll_heartbeats(std::chrono::milliseconds wait) {
  const auto until = Clock::now() + wait;
  while (Clock::now() < until && !stop_requested()) {
    io_.status.wait_for_data(std::chrono::milliseconds(50));
    drain_status();
  }
}

std::size_t ExperienceIntake::await_stops(std::chrono::milliseconds wait,
                                          const std::function<void()>& repeat) {
  if (feed_) return 0;
  const auto until = Clock::now() + wait;
  auto next_repeat = Clock::now() + std::chrono::seconds(1);
  drain_status();
  while (actors_.alive() > 0 && Clock::now() < until) {
    if (Clock::now() >= next_repeat) {
      repeat();
      next_repeat += std::chrono::seconds(1);
    }
    io_.status.wait_for_data(std::chrono::milliseconds(50));
    drain_status();
  }
  return actors_.alive();
}

bool ExperienceIntake::full(std::uint32_t sync_chunks) const {
  return assembler_.full(actors_.ids(), sync_chunks, feed_ != nullptr);
}

std::string ExperienceIntake::log_gap() const {
  if (!feed_ || !sync_ || feed_->exhausted() || !assembler_.empty()) return "";
  const std::uint64_t next = feed_->oldest_chunk_version();
  if (next <= state_.policy_version()) return "";
  return "experience log: no recorded chunk of policy v" + std::to_string(state_.policy_version()) +
         " (the next are of v" + std::to_string(next) +
         "); the recording missed them, so a sync run cannot be reproduced from it (was the "
         "recorder matched with the actors only after they had started?)";
}

void ExperienceIntake::settle() {
  const auto deadline = Clock::now() + std::chrono::seconds(2);
  // Episode ends are reliable and kept; depth frames are samples (KEEP_LAST) that a burst
  // can overwrite, so the wait is short.
  while (!assembler_.records_complete() && !stop_requested()) {
    if (Clock::now() > deadline) {
      std::cerr << "learner: sync iteration " << state_.iteration() + 1 << ": episode ends "
                << "or depth frames announced by its chunks did not all arrive within 2 s; "
                << "going on without (this iteration's metrics may differ from a rerun)\n";
      break;
    }
    // Not the wait set: a chunk waiting for the next iteration would wake it at once.
    io_.episode_end.wait_for_data(std::chrono::milliseconds(5));
    drain_episodes();
    drain_depth();
  }
  const IterationAssembler::Settled s = assembler_.settle();
  for (const msg::EpisodeEnd& e : s.episodes) state_.apply_episode(e);
  for (const msg::DepthFrame& f : s.frames) state_.add_frame(f);
}

void ExperienceIntake::drain_status() {
  msg::ActorStatus s;
  while (io_.status.take(s)) {
    if (s.run_id() == cfg_.run.run_id) actors_.heartbeat(s, Clock::now());
  }
  actors_.expire(Clock::now());
}

void ExperienceIntake::drain_episodes() {
  msg::EpisodeEnd e;
  while (io_.episode_end.take(e)) accept_episode(e);
}

void ExperienceIntake::drain_depth() {
  msg::DepthFrame f;
  while (io_.depth.take(f)) accept_frame(f);
}

void ExperienceIntake::accept_episode(msg::EpisodeEnd& e) {
  if (!records_.admit(e)) return;
  if (sync_) {
    assembler_.hold(std::move(e));
  } else {
    state_.apply_episode(e);
  }
}

void ExperienceIntake::accept_frame(msg::DepthFrame& f) {
  if (!records_.admit(f)) return;
  if (sync_) {
    assembler_.hold(std::move(f));
  } else {
    state_.add_frame(f);
  }
}

void ExperienceIntake::accept_chunk(msg::ExperienceChunkV2& c) {
  const std::uint32_t actor = c.actor_id();
  const std::string why =
      assembler_.add_chunk(c, state_.policy_version(), state_.encoder_version());
  if (!why.empty()) {
    if (why != "stale_policy" && why != "stale_encoder") {
      std::cerr << "learner: dropped a chunk (" << why << "): " << assembler_.gate().last_detail()
                << "\n";
    }
    return;
  }
  last_progress_ = Clock::now();
  actors_.contributed(actor);
}

}  // namespace navrl::learner
