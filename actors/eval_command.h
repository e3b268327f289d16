#pragma once

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::actors {

// `navrl eval` (and the hidden `navrl eval-worker` it starts).
void register_eval_command(cli::CommandRegistry& registry);

}  // namespace navrl::actors
