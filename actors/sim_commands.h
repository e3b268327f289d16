#pragma once
namespace navrl::cli {
class CommandRegistry;
}
namespace navrl::actors {
// `navrl render` and `navrl bench sim`.
void register_sim_commands(cli::CommandRegistry& registry);
}  // namespace navrl::actors
