#pragma once
// `navrl record`, `navrl replay`, `navrl log info` and `navrl log export`.
#include <cstdint>
#include <string>

#include "cli/app.h"
#include "log/experience_log.h"

namespace navrl::log {

void register_log_commands(cli::CommandRegistry& registry);

// Writes the log's depth frames selected by `filter` (its topics are ignored) to a depth
// dataset (HDF5, as navrl dataset writes); returns how many. Throws LogError if none.
std::uint64_t export_depth_frames(const std::string& log, const std::string& h5, LogFilter filter);

}  // namespace navrl::log
