#include "actors/commands.h"

#include "actors/dataset_command.h"
#include "actors/sim_commands.h"
#include "cli/app.h"

namespace navrl::actors {

void register_commands(cli::CommandRegistry& registry) {
  register_sim_commands(registry);
  register_dataset_command(registry);
  // `navrl actor` and `navrl eval` join here with their issues.
}

}  // namespace navrl::actors
