#include "actors/commands.h"

#include "cli/app.h"

namespace navrl::actors {

void register_commands(cli::CommandRegistry& registry) {
  // None yet: `navrl actor`, `navrl dataset`, `navrl eval`, `navrl render` and
  // `navrl bench sim` are added here by the simulation, dataset and training issues.
  (void)registry;
}

}  // namespace navrl::actors
