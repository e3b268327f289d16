#include "learner/actor_registry.h"

#include <algorithm>
#include <ostream>

namespace navrl::learner {

void ActorRegistry::heartbeat(const msg::ActorStatus& s, Clock::time_point now) {
  auto [it, fresh] = actors_.try_emplace(s.actor_id());
  if (fresh) {
    log_ << "learner: actor " << s.actor_id() << " joined (" << s.hostname() << " pid " << s.pid()
         << ", " << s.num_envs() << " envs)\n";
  }
  it->second.last_seen = now;
  it->second.status = s;
  if (s.state() == msg::STOPPING) {
    log_ << "learner: actor " << s.actor_id() << " stopped\n";
    forget(s.actor_id());
  }
}

void ActorRegistry::expire(Clock::time_point now) {
  std::vector<std::uint32_t> silent;
  for (const auto& [id, a] : actors_) {
    if (now - a.last_seen > std::chrono::duration<double>(timeout_s_)) silent.push_back(id);
  }
  for (const std::uint32_t id : silent) {
    log_ << "learner: actor " << id << " silent for " << timeout_s_ << " s, counted as gone\n";
    forget(id);
  }
}

std::vector<std::uint32_t> ActorRegistry::writing_unheard() const {
  std::vector<std::uint32_t> out;
  for (const auto& [id, a] : actors_) {
    if (a.status.chunks_sent() > 0 && !contributing_.count(id)) out.push_back(id);
  }
  return out;
}

void ActorRegistry::contributed(std::uint32_t actor_id) {
  if (contributing_.insert(actor_id).second) {
    log_ << "learner: actor " << actor_id << " contributing (first chunk accepted "
         << "since it joined)\n";
  }
}

void ActorRegistry::forget(std::uint32_t actor_id) {
  contributing_.erase(actor_id);
  actors_.erase(actor_id);
}

std::vector<std::uint32_t> ActorRegistry::ids() const {
  std::vector<std::uint32_t> v;
  for (const auto& [id, a] : actors_) v.push_back(id);
  return v;
}

std::uint64_t ActorRegistry::total_envs() const {
  std::uint64_t n = 0;
  for (const auto& [id, a] : actors_) n += a.status.num_envs();
  return n;
}

std::uint32_t ActorRegistry::chunks_per_actor(int steps, int horizon, int default_envs) const {
  std::uint64_t envs = total_envs();
  if (envs == 0) envs = static_cast<std::uint64_t>(default_envs);
  const std::uint64_t per = envs * static_cast<std::uint64_t>(horizon);
  return static_cast<std::uint32_t>(
      std::max<std::uint64_t>(1, (static_cast<std::uint64_t>(steps) + per - 1) / per));
}

std::uint64_t ActorRegistry::max_policy_version() const {
  std::uint64_t v = 0;
  for (const auto& [id, a] : actors_) v = std::max(v, a.status.policy_version());
  return v;
}

std::uint64_t ActorRegistry::max_encoder_version() const {
  std::uint64_t v = 0;
  for (const auto& [id, a] : actors_) v = std::max(v, a.status.encoder_version());
  return v;
}

}  // namespace navrl::learner
