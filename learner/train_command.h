#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "config/config.h"

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::learner {

// Where `navrl train` runs its processes: train.cpus, else the cores this process may use.
struct TrainCores {
  int learner = 0;
  std::vector<int> actors;  // the core of actor i; train.actors of them (0: one per core)
};
TrainCores train_cores(const Config& cfg);

// The stage times actor `actor` of a `navrl train` run writes at exit (actors/actor_timing.h).
std::string actor_timing_path(const std::string& run_dir, std::size_t actor);

// `navrl train`: the main job (learner + supervised actor processes on this machine).
void register_train_command(cli::CommandRegistry& registry);

}  // namespace navrl::learner
