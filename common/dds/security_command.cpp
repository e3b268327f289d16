#include "dds/security_command.h"

#include <iostream>
#include <memory>

#include "dds/security.h"

namespace navrl::dds {

void register_security_commands(cli::CommandRegistry& registry) {
  CLI::App& group = registry.group("security", "DDS Security: certificates and permissions");
  auto o = std::make_shared<SecurityInitOptions>();
  CLI::App& init = registry.add(
      &group, "init",
      "make a CA, a signed governance document and one identity with signed permissions per "
      "role (learner, actor_0..N-1, actor, recorder, monitor) for --security DIR",
      [o](const Config&) {
        const auto ids = init_security(*o);
        std::cout << "security init: CA, governance and " << ids.size() << " identities in "
                  << o->out_dir << " (";
        for (std::size_t i = 0; i < ids.size(); ++i) std::cout << (i ? ", " : "") << ids[i];
        std::cout << "), valid " << o->days << " days for topics navrl/" << o->run_id
                  << "/...\nsecurity init: run any subcommand with --security " << o->out_dir
                  << "; keep " << o->out_dir << "/ca_key.pem off the training machines\n";
        return 0;
      },
      /*print_config=*/false);
  init.add_option("--out", o->out_dir, "directory to write")->required();
  init.add_option("--actors", o->actors, "per-actor identities actor_0 .. actor_{N-1}")
      ->check(CLI::Range(0, 1024));
  init.add_option("--days", o->days, "validity of the certificates and permissions [days]")
      ->check(CLI::Range(1, 36500));
  init.add_option("--run-id", o->run_id, "allow only this run's topics ('*': any run)");
  init.add_flag("--force", o->force, "replace the files of an existing directory");
}

}  // namespace navrl::dds
