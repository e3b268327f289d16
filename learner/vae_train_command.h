#pragma once
namespace navrl::cli {
class CommandRegistry;
}
namespace navrl::learner {
// `navrl vae-train`: trains and evaluates the VAE from depth dataset files.
void register_vae_train_command(cli::CommandRegistry& registry);
}  // namespace navrl::learner
