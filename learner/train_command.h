#pragma once

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::learner {

// `navrl train`: the main job (learner + supervised actor processes on this machine).
void register_train_command(cli::CommandRegistry& registry);

}  // namespace navrl::learner
