#pragma once
// The actor process (`navrl actor`, DESIGN.md §1): an EnvPool of B envs, batched inference
// (fast encoder -> mu, then the actor-critic) on one core, experience chunks of T steps,
// sampled depth frames, episode ends and a heartbeat over DDS. Weights and control are
// applied between chunks, so every chunk comes from exactly one policy version; an actor
// started late receives the current weights at once (TRANSIENT_LOCAL).

#include <cstdint>
#include <string>

#include "config/config.h"

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::actors {

struct ActorOptions {
  std::uint32_t id = 0;
  int cpu = -1;             // >= 0: pin this process to the core
  double max_seconds = 0;   // > 0: stop after this long (tests)
  std::string timing_json;  // non-empty: write the stage times here at exit (actor_timing.h)
};

// Runs until SIGINT/SIGTERM, a STOP control or max_seconds; returns the exit code.
int run_actor(const Config& cfg, const ActorOptions& options);

void register_actor_command(cli::CommandRegistry& registry);

}  // namespace navrl::actors
