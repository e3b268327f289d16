#include "learner/commands.h"

#include "cli/app.h"
#include "learner/vae_train_command.h"

namespace navrl::learner {

void register_commands(cli::CommandRegistry& registry) {
  register_vae_train_command(registry);
  // `navrl learner` and `navrl train` join here with the training issue.
}

}  // namespace navrl::learner
