#pragma once

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::learner {

// `navrl bench e2e`: navrl train's accepted env-steps/s on this machine, split by stage.
void register_bench_e2e(cli::CommandRegistry& registry);

}  // namespace navrl::learner
