// navrl: the one executable. Each folder registers its own subcommands.
#include "actors/commands.h"
#include "cli/app.h"
#include "cli/common_commands.h"
#include "learner/commands.h"

int main(int argc, char** argv) {
  return navrl::cli::run_main(
      argc, argv,
      {navrl::cli::register_common_commands, navrl::actors::register_commands,
       navrl::learner::register_commands});
}
