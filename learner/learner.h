#pragma once
// The learner loop (`navrl learner`, DESIGN.md §1): takes experience from actors over DDS
// (or from a recorded log), assembles PPO iterations (sync or async), fine-tunes the VAE
// from a reservoir of depth frames, runs the curriculum, broadcasts weights and control,
// writes metrics, plots and checkpoints into the run directory, and stops on the run's
// criteria (train.*). The command around it (core pinning, --record, --from-log) is
// learner/learner_command.h.

#include <memory>
#include <string>

#include "config/config.h"

namespace navrl::learner {

class LogFeed;

struct LearnerOptions {
  bool resume = false;   // continue from <run_dir>/checkpoints/latest.ckpt
  int level = -1;        // >= 0: start at this curriculum level (overrides the checkpoint's)
  int cpu = -1;          // >= 0: pin the process to this core
  std::string from_log;  // train on this experience log (navrl record) instead of actors
  std::string record;    // record the run's topics to this log from a thread of the learner
};

// Runs the loop until a stop criterion or a signal (exit code 0). With `feed`, experience
// comes from that log instead of DDS.
int run_learner_loop(const Config& cfg, const LearnerOptions& options,
                     std::unique_ptr<LogFeed> feed);

// What the learner's log says, after its stop reason, just before it broadcasts STOP.
inline constexpr const char* kStoppingActors = "telling the actors to stop";

// The reference VAE of a preset committed under deploy/models/ ("" if there is none).
std::string reference_vae_path(const Config& cfg);

}  // namespace navrl::learner
