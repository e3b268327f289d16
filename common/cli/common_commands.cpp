#include "cli/common_commands.h"

#include <iostream>
#include <memory>

#include "cli/app.h"
#include "dds/bench_dds.h"
#include "dds/security_command.h"
#include "log/log_commands.h"

namespace navrl::cli {

void register_common_commands(CommandRegistry& registry) {
  auto output = std::make_shared<std::string>();
  CLI::App& config = registry.add(
      nullptr, "config", "validate and print the effective configuration",
      [output](const Config& cfg) {
        std::cout << "# effective configuration\n" << to_yaml(cfg);
        if (!output->empty()) {
          save_config(cfg, *output);
          std::cerr << "navrl config: wrote " << *output << "\n";
        }
        return 0;
      },
      /*print_config=*/false);
  config.add_option("--output,-o", *output, "also write it to this YAML file");
  dds::register_bench_dds(registry);
  dds::register_security_commands(registry);
  log::register_log_commands(registry);
}

}  // namespace navrl::cli
