#pragma once
// `navrl train --seeds`: what the runs of one command over several seeds add up to. Per
// curriculum level, when it passed in each run, the median over all the runs (a run that did
// not pass a level counts as later than any that did, so the median exists only when more
// than half passed) and the median and range over those that passed; per run, its end and
// its best validation score. Read from each run's summary.json.

#include <filesystem>
#include <string>
#include <vector>

#include "config/config.h"
#include "util/json.h"

namespace navrl::learner {

struct SeedsReport {
  std::string markdown;  // seeds.md
  JsonObject json;       // seeds.json
};

// `runs`: the run directories in seed order (<run-dir>/seed-<S>); `seeds` the same length.
SeedsReport seeds_report(const std::vector<std::filesystem::path>& runs,
                         const std::vector<std::int64_t>& seeds, const LearnerConfig& learner);

}  // namespace navrl::learner
