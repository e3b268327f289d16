#pragma once

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::actors {

// `navrl check-layout`: can the drone's collision body fly from spawn to goal in each layout
// (and in random worlds of curriculum levels)? See sim/solvability.h.
void register_check_layout_command(cli::CommandRegistry& registry);

}  // namespace navrl::actors
