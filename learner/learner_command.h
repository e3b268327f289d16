#pragma once
// `navrl learner`: the learner loop (learner/learner.h) as a process: pinned to a core,
// optionally recording its run (--record) or training from a recorded log (--from-log).

#include "config/config.h"
#include "learner/learner.h"

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::learner {

// Exit code 0 when a stop criterion or a signal ended the run.
int run_learner(const Config& cfg, const LearnerOptions& options);

void register_learner_command(cli::CommandRegistry& registry);
// `navrl policy-file CHECKPOINT -o FILE`.
void register_policy_file_command(cli::CommandRegistry& registry);

}  // namespace navrl::learner
