#pragma once
// `navrl sysid`: identify the closed-loop first-order response (common/sysid/sysid.h) from an
// experience log, a CSV flight log, or an excitation flight of one of the simulator's modes.

#include "cli/app.h"

namespace navrl::actors {

void register_sysid_command(cli::CommandRegistry& registry);

}  // namespace navrl::actors
