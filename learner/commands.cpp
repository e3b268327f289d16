#include "learner/commands.h"

#include "cli/app.h"

namespace navrl::learner {

void register_commands(cli::CommandRegistry& registry) {
  // None yet: `navrl learner`, `navrl train` and `navrl vae-train` are added here by the
  // networks and training issues.
  (void)registry;
}

}  // namespace navrl::learner
