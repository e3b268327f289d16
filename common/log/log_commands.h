#pragma once
// `navrl record`, `navrl replay`, `navrl log info` and `navrl log export`.
#include "cli/app.h"

namespace navrl::log {

void register_log_commands(cli::CommandRegistry& registry);

}  // namespace navrl::log
