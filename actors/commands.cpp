#include "actors/commands.h"

#include "actors/actor.h"
#include "actors/check_layout_command.h"
#include "actors/dataset_command.h"
#include "actors/eval_command.h"
#include "actors/export_command.h"
#include "actors/sim_commands.h"
#include "actors/sysid_command.h"
#include "cli/app.h"

namespace navrl::actors {

void register_commands(cli::CommandRegistry& registry) {
  register_sim_commands(registry);
  register_dataset_command(registry);
  register_actor_command(registry);
  register_eval_command(registry);
  register_check_layout_command(registry);
  register_sysid_command(registry);
  register_export_command(registry);
}

}  // namespace navrl::actors
