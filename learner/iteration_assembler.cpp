#include "learner/iteration_assembler.h"

#include <algorithm>
#include <map>
#include <tuple>

namespace navrl::learner {

IterationAssembler::IterationAssembler(const std::string& run_id, const PpoConfig& ppo,
                                       int rnn_units, bool symmetric)
    : sync_(ppo.mode == "sync"),
      target_steps_(static_cast<std::uint64_t>(ppo.steps_per_iteration)),
      gate_(run_id, ppo, rnn_units, symmetric) {}

std::string IterationAssembler::add_chunk(msg::ExperienceChunkV2& c, std::uint64_t policy_version,
                                          std::uint64_t encoder_version) {
  std::string why = gate_.admit(c, policy_version, encoder_version);
  if (!why.empty()) return why;
  if (pending_.empty()) first_chunk_ = Clock::now();
  steps_ += static_cast<std::uint64_t>(c.num_steps()) * c.num_envs();
  lag_sum_ += static_cast<double>(policy_version - c.policy_version());
  pending_.push_back(std::move(c));
  return "";
}

bool IterationAssembler::wants_more() const { return sync_ || steps_ < target_steps_; }

bool IterationAssembler::full(const std::vector<std::uint32_t>& alive, std::uint32_t sync_chunks,
                              bool from_log) const {
  if (!sync_) return steps_ >= target_steps_;
  if (pending_.empty()) return false;
  if (from_log) return true;
  std::map<std::uint32_t, std::uint32_t> per_actor;
  for (const std::uint32_t id : alive) per_actor[id] = 0;
  for (const msg::ExperienceChunkV2& c : pending_) ++per_actor[c.actor_id()];
  for (const auto& [id, n] : per_actor) {
    if (n < sync_chunks) return false;
  }
  return true;
}

std::uint64_t IterationAssembler::version() const {
  std::uint64_t v = 0;
  for (const msg::ExperienceChunkV2& c : pending_) v = std::max(v, c.policy_version());
  return v;
}

bool IterationAssembler::records_complete() const {
  const std::uint64_t v = version();
  std::map<std::uint32_t, std::uint64_t> want_episodes, want_frames;
  for (const msg::ExperienceChunkV2& c : pending_) {
    std::uint64_t ends = 0;
    for (std::size_t i = 0; i < c.terminated().size(); ++i) {
      ends += c.terminated()[i] || c.truncated()[i];
    }
    want_episodes[c.actor_id()] += ends;
    want_frames[c.actor_id()] += c.depth_frames();
  }
  std::map<std::uint32_t, std::uint64_t> episodes, frames;
  for (const auto& e : held_episodes_) episodes[e.actor_id()] += e.policy_version() == v;
  for (const auto& f : held_frames_) frames[f.actor_id()] += f.policy_version() == v;
  for (const auto& [a, n] : want_episodes) {
    if (episodes[a] < n) return false;
  }
  for (const auto& [a, n] : want_frames) {
    if (frames[a] < n) return false;
  }
  return true;
}

IterationAssembler::Settled IterationAssembler::settle() {
  const std::uint64_t v = version();
  auto key_e = [](const msg::EpisodeEnd& e) {
    return std::make_tuple(e.policy_version(), e.actor_id(), e.episode_index());
  };
  auto key_f = [](const msg::DepthFrame& f) {
    return std::make_tuple(f.policy_version(), f.actor_id(), f.sequence_number());
  };
  std::sort(held_episodes_.begin(), held_episodes_.end(),
            [&](const auto& a, const auto& b) { return key_e(a) < key_e(b); });
  std::sort(held_frames_.begin(), held_frames_.end(),
            [&](const auto& a, const auto& b) { return key_f(a) < key_f(b); });
  auto split = [v](auto& held) {
    const auto first_newer = std::find_if(held.begin(), held.end(),
                                          [v](const auto& r) { return r.policy_version() > v; });
    std::decay_t<decltype(held)> out(std::make_move_iterator(held.begin()),
                                     std::make_move_iterator(first_newer));
    held.erase(held.begin(), first_newer);
    return out;
  };
  Settled s;
  s.episodes = split(held_episodes_);
  s.frames = split(held_frames_);
  return s;
}

IterationAssembler::Iteration IterationAssembler::take() {
  Iteration it;
  if (sync_) {
    std::sort(pending_.begin(), pending_.end(), [](const auto& a, const auto& b) {
      return std::make_pair(a.actor_id(), a.sequence_number()) <
             std::make_pair(b.actor_id(), b.sequence_number());
    });
  }
  it.mean_policy_lag = pending_.empty() ? 0.0 : lag_sum_ / static_cast<double>(pending_.size());
  it.chunks = std::move(pending_);
  pending_.clear();
  steps_ = 0;
  lag_sum_ = 0;
  return it;
}

}  // namespace navrl::learner
