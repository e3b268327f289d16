#pragma once
// Depth frames of an experience log as a depth dataset (HDF5, as navrl dataset writes), for
// navrl log export and navrl vae-train --data LOG.db3.

#include <cstdint>
#include <string>

#include "log/experience_log.h"

namespace navrl::log {

// Writes the log's depth frames selected by `filter` (its topics are ignored) to `h5`;
// returns how many. Malformed frames are skipped and reported. Throws LogError if none.
std::uint64_t export_depth_frames(const std::string& log, const std::string& h5, LogFilter filter);

}  // namespace navrl::log
