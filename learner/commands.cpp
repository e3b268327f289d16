#include "learner/commands.h"

#include "cli/app.h"
#include "learner/bench_e2e.h"
#include "learner/bench_nets.h"
#include "learner/learner_command.h"
#include "learner/train_command.h"
#include "learner/vae_train_command.h"

namespace navrl::learner {

void register_commands(cli::CommandRegistry& registry) {
  register_vae_train_command(registry);
  register_bench_nets(registry);
  register_bench_e2e(registry);
  register_learner_command(registry);
  register_policy_file_command(registry);
  register_train_command(registry);
}

}  // namespace navrl::learner
