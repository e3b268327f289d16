#pragma once
// `navrl record`, `navrl replay`, `navrl log info` and `navrl log export`.
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "cli/app.h"
#include "log/experience_log.h"

namespace navrl::log {

void register_log_commands(cli::CommandRegistry& registry);

struct RecordOptions {
  std::string output;  // log file to create
  std::vector<std::string> topics{"experience",  "depth",  "weights",
                                  "episode_end", "status", "control"};
  double max_mb = 0;      // split size (0: one file)
  double duration_s = 0;  // stop after this long (0: at a stop request)
  int commit_ms = 200;    // at most this much is lost on a crash
};

// Records the run's topics until SIGINT/SIGTERM, `stop` (may be null) or duration_s; runs
// on its own DDS participant, so the learner can run it in a thread (learner --record).
int record(const Config& cfg, const RecordOptions& options, const std::atomic<bool>* stop);

// Writes the log's depth frames selected by `filter` (its topics are ignored) to a depth
// dataset (HDF5, as navrl dataset writes); returns how many. Throws LogError if none.
std::uint64_t export_depth_frames(const std::string& log, const std::string& h5, LogFilter filter);

}  // namespace navrl::log
