#pragma once
// `navrl record` as a library function: a run's DDS topics into an experience log (WAL
// SQLite, rosbag2 layout; log/experience_log.h), on a participant of its own, so the
// learner can also run it in a thread (learner --record, navrl train --record).

#include <atomic>
#include <string>
#include <vector>

#include "config/config.h"

namespace navrl::log {

struct RecordOptions {
  std::string output;  // log file to create
  std::vector<std::string> topics{"experience",  "depth",  "weights",
                                  "episode_end", "status", "control"};
  double max_mb = 0;      // split size (0: one file)
  double duration_s = 0;  // stop after this long (0: at a stop request)
  int commit_ms = 200;    // at most this much is lost on a crash
};

// Records the run's topics until SIGINT/SIGTERM, `stop` (may be null) or duration_s;
// prints a progress line every 2 s. Returns the exit code.
int record(const Config& cfg, const RecordOptions& options, const std::atomic<bool>* stop);

}  // namespace navrl::log
