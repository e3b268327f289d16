#pragma once
namespace navrl::cli {
class CommandRegistry;
}
namespace navrl::learner {
// `navrl bench nets`: encoder inference, VAE training and actor-critic speed per core.
void register_bench_nets(cli::CommandRegistry& registry);
}  // namespace navrl::learner
