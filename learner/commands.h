#pragma once
namespace navrl::cli {
class CommandRegistry;
}
namespace navrl::learner {
// The learner-side subcommands (learner, train, vae-train arrive with their issues).
void register_commands(cli::CommandRegistry& registry);
}  // namespace navrl::learner
