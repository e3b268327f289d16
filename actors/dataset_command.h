#pragma once
namespace navrl::cli {
class CommandRegistry;
}
namespace navrl::actors {
// `navrl dataset`: depth images for VAE pretraining (thesis §6.1), in worker processes.
void register_dataset_command(cli::CommandRegistry& registry);
}  // namespace navrl::actors
