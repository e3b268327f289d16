#pragma once
// The `navrl` command line: one executable, git-style subcommands (CLI11). Each folder's
// library registers its subcommands in a CommandRegistry; every subcommand gets the shared
// configuration options (--config, --set, --dds-profile, --discovery), so all of them load,
// validate and print the configuration the same way.
//
// Exit codes: 0 success, 1 runtime failure, 2 bad command line or configuration.

#include <CLI/CLI.hpp>
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "config/config.h"

namespace navrl::cli {

// The options every subcommand shares.
struct CommonOptions {
  ConfigSources sources;
  std::string discovery;  // --discovery host:port (or NAVRL_DISCOVERY), sets dds.discovery
  std::string security;   // --security DIR, sets dds.security
};

class CommandRegistry {
 public:
  explicit CommandRegistry(CLI::App& root) : root_(root) {}

  // A grouping command such as "bench" that only holds subcommands; created on first use.
  CLI::App& group(const std::string& name, const std::string& description);
  // Adds a runnable subcommand under `parent` (root if null) with the common options.
  // `run` receives the loaded, validated, printed configuration and returns the exit code.
  // print_config=false for commands that print the configuration themselves.
  CLI::App& add(CLI::App* parent, const std::string& name, const std::string& description,
                std::function<int(const Config&)> run, bool print_config = true);

  CLI::App& root() { return root_; }
  // Runs the subcommand that was parsed; returns its exit code (2 if none was given).
  int run_parsed(std::ostream& log);

 private:
  struct Entry {
    CLI::App* app;
    std::unique_ptr<CommonOptions> options;
    std::function<int(const Config&)> run;
    bool print_config;
  };
  CLI::App& root_;
  std::map<std::string, CLI::App*> groups_;
  std::vector<Entry> entries_;
};

// Loads and validates the configuration of a subcommand's options (throws ConfigError).
Config resolve_config(const CommonOptions& options);
// Prints "# effective configuration" and the YAML to `log`.
void print_config(const Config& config, std::ostream& log);

using Registration = void (*)(CommandRegistry&);
// navrl's main: builds the app from the registrations, parses, runs, maps errors to exit
// codes. Installs the SIGINT/SIGTERM stop handlers.
int run_main(int argc, char** argv, const std::vector<Registration>& registrations);

// The absolute path of the running executable (/proc/self/exe), to start helper processes.
std::string self_executable();

}  // namespace navrl::cli
