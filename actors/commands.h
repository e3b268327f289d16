#pragma once
namespace navrl::cli {
class CommandRegistry;
}
namespace navrl::actors {
// The actor-side subcommands (actor, dataset, eval, bench sim arrive with their issues).
void register_commands(cli::CommandRegistry& registry);
}  // namespace navrl::actors
