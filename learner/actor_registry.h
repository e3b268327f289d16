#pragma once
// The actors a learner knows from their heartbeats (ActorStatus): who is alive, how many
// envs they step, which versions they hold, and who has contributed an accepted chunk since
// joining. An actor is gone when it says STOPPING or stays silent for the timeout. Joins,
// stops, timeouts and first contributions are logged (the multi-host tests time recovery
// by them). DDS-free: the learner hands in the samples it took.

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <set>
#include <vector>

#include "actor_status.h"

namespace navrl::learner {

class ActorRegistry {
 public:
  using Clock = std::chrono::steady_clock;

  ActorRegistry(double timeout_s, std::ostream& log) : timeout_s_(timeout_s), log_(log) {}

  // A heartbeat of this run (the caller checked the run id).
  void heartbeat(const msg::ActorStatus& s, Clock::time_point now);
  // Forgets actors silent for longer than the timeout.
  void expire(Clock::time_point now);
  // The first accepted chunk of an actor since it joined is logged.
  void contributed(std::uint32_t actor_id);

  std::size_t alive() const { return actors_.size(); }
  std::vector<std::uint32_t> ids() const;
  // Envs over the actors alive (0 without any).
  std::uint64_t total_envs() const;
  // Sync mode: chunks each actor sends per policy version so that the actors alive fill
  // `steps` transitions of `horizon` steps (counting `default_envs` while none is known).
  std::uint32_t chunks_per_actor(int steps, int horizon, int default_envs) const;
  // Actors alive whose heartbeats report chunks sent but none of which has reached the
  // gate as accepted: an actor of another navrl version (its experience type is not this
  // learner's, idl/README.md) or one whose experience writes do not get through.
  std::vector<std::uint32_t> writing_unheard() const;
  // The newest policy and encoder versions any actor alive holds.
  std::uint64_t max_policy_version() const;
  std::uint64_t max_encoder_version() const;

 private:
  struct Actor {
    Clock::time_point last_seen;
    msg::ActorStatus status;
  };
  void forget(std::uint32_t actor_id);
  double timeout_s_;
  std::ostream& log_;
  std::map<std::uint32_t, Actor> actors_;
  std::set<std::uint32_t> contributing_;
};

}  // namespace navrl::learner
