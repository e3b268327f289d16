#include "cli/app.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "config/config_io.h"
#include "dds/participant.h"
#include "messages/weights_codec.h"
#include "util/stop.h"

namespace navrl::cli {

CLI::App& CommandRegistry::group(const std::string& name, const std::string& description) {
  if (auto it = groups_.find(name); it != groups_.end()) return *it->second;
  CLI::App* g = root_.add_subcommand(name, description);
  g->require_subcommand(1);
  groups_[name] = g;
  return *g;
}

CLI::App& CommandRegistry::add(CLI::App* parent, const std::string& name,
                               const std::string& description,
                               std::function<int(const Config&)> run, bool print) {
  CLI::App& owner = parent ? *parent : root_;
  CLI::App* sub = owner.add_subcommand(name, description);
  auto options = std::make_unique<CommonOptions>();
  sub->add_option("--config", options->sources.files,
                  "YAML config file(s), applied in order over the embedded defaults")
      ->check(CLI::ExistingFile);
  sub->add_option("--preset", options->sources.preset,
                  "fast (128x72 depth, the default) or thesis (480x270)")
      ->check(CLI::IsMember({"fast", "thesis"}));
  sub->add_option("--set", options->sources.overrides,
                  "override one key, e.g. --set dds.domain_id=3 (repeatable)");
  sub->add_option("--dds-profile", options->sources.dds_profile,
                  "DDS transport: local, multihost, builtin or a Fast DDS XML file");
  sub->add_option("--discovery", options->discovery,
                  "host:port of a fast-discovery-server (also env NAVRL_DISCOVERY)");
  sub->add_option("--security", options->security,
                  "DDS Security: a directory made by `navrl security init` (sets dds.security)");
  entries_.push_back(Entry{sub, std::move(options), std::move(run), print});
  return *sub;
}

int CommandRegistry::run_parsed(std::ostream& log) {
  for (Entry& e : entries_) {
    if (!e.app->parsed()) continue;
    const Config config = resolve_config(*e.options);
    if (e.print_config) print_config(config, log);
    return e.run(config);
  }
  log << root_.help();
  return 2;
}

Config resolve_config(const CommonOptions& options) {
  ConfigSources sources = options.sources;
  std::string discovery = options.discovery;
  if (discovery.empty()) {
    if (const char* env = std::getenv("NAVRL_DISCOVERY"); env && *env) discovery = env;
  }
  if (!discovery.empty()) sources.overrides.push_back("dds.discovery=" + discovery);
  if (!options.security.empty()) sources.overrides.push_back("dds.security=" + options.security);
  return load_config(sources);
}

void print_config(const Config& config, std::ostream& log) {
  log << "# effective configuration\n" << to_yaml(config) << std::flush;
}

namespace {

// The first word of the command line that names no subcommand where one is required
// ("" if there is none). CLI11 would answer `navrl nonsense --help` with the top-level help
// and exit 0; a typo must say what was wrong instead.
std::string unknown_subcommand(const CLI::App& root, int argc, char** argv, std::string* path) {
  const CLI::App* app = &root;
  *path = "navrl";
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') break;  // options: CLI11's to check
    const auto subs = app->get_subcommands([](const CLI::App*) { return true; });
    if (subs.empty()) break;  // a runnable command: the rest are its arguments
    const auto it = std::find_if(subs.begin(), subs.end(),
                                 [&](const CLI::App* s) { return s->check_name(word); });
    if (it == subs.end()) return word;
    app = *it;
    *path += " " + word;
  }
  return "";
}

}  // namespace

int run_main(int argc, char** argv, const std::vector<Registration>& registrations) {
  CLI::App app{
      "navrl: trains depth-camera navigation policies for quadrotors with "
      "distributed actors and a PPO learner over Fast DDS"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "navrl 0.1.0");
  CommandRegistry registry(app);
  for (Registration r : registrations) r(registry);
  install_stop_signal_handlers();
  std::string where;
  if (const std::string bad = unknown_subcommand(app, argc, argv, &where); !bad.empty()) {
    std::cerr << "navrl: unknown subcommand '" << bad << "' of '" << where << "'; '" << where
              << " --help' lists them\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    return registry.run_parsed(std::cerr);
  } catch (const config::ConfigError& e) {
    std::cerr << "navrl: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "navrl: error: " << e.what() << "\n";
    return 1;
  }
}

std::string self_executable() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

}  // namespace navrl::cli
