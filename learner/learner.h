#pragma once
// The learner process (`navrl learner`, DESIGN.md §1): validates and assembles experience
// chunks into PPO iterations (sync or async), fine-tunes the VAE from a reservoir of depth
// frames, runs the curriculum, broadcasts weights and control, writes metrics, plots and
// checkpoints into the run directory, and stops on the run's criteria (train.*).

#include <string>

#include "config/config.h"

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::learner {

struct LearnerOptions {
  bool resume = false;   // continue from <run_dir>/checkpoints/latest.ckpt
  int level = -1;        // >= 0: start at this curriculum level (overrides the checkpoint's)
  int cpu = -1;          // >= 0: pin the process to this core
  std::string from_log;  // train on this experience log (navrl record) instead of actors
  std::string record;    // record the run's topics to this log from a thread of the learner
};

// Exit code 0 when a stop criterion or a signal ended the run.
int run_learner(const Config& cfg, const LearnerOptions& options);

// The reference VAE of a preset committed under deploy/models/ ("" if there is none).
std::string reference_vae_path(const Config& cfg);

void register_learner_command(cli::CommandRegistry& registry);

}  // namespace navrl::learner
