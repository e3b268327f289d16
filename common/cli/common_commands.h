#pragma once
namespace navrl::cli {
class CommandRegistry;
// `navrl config` and `navrl bench dds`.
void register_common_commands(CommandRegistry& registry);
}  // namespace navrl::cli
