#pragma once
// navrl's configuration: plain structs with in-class defaults (the embedded defaults),
// described once for the YAML loader (STYLE.md §3). Every subcommand reads the same tree;
// later sections (sim, ppo, vae, ...) are added here by the issues that use them.

#include <cstdint>
#include <string>
#include <vector>

#include "config/fields.h"

namespace navrl {

struct RunConfig {
  std::string run_id = "navrl";  // topic prefix: runs with different ids never mix
  std::int64_t seed = 1;         // root of every RNG (STYLE.md §9)
  std::string run_dir = "runs/latest";

  void describe(config::Fields& f);
};

struct DdsConfig {
  int domain_id = 0;
  // "local": deploy/dds/local.xml (large shared memory + UDP), "multihost": deploy/dds/
  // multihost.xml (UDP + discovery server), "builtin": Fast DDS' default transports, or a
  // path to any Fast DDS XML profiles file. FASTRTPS_DEFAULT_PROFILES_FILE, when set,
  // replaces the default "local".
  std::string profile = "local";
  std::string participant_profile;  // profile name inside the XML; "" = the file's default
  std::string discovery;            // "host:port" of a fast-discovery-server; "" = none
  std::int64_t weights_max_bytes = 256LL << 20;  // larger blobs are refused [bytes]
  int experience_writer_depth = 64;   // unacknowledged chunks before write() blocks
  int experience_reader_depth = 256;  // chunks the learner buffers before backpressure
  int depth_writer_depth = 4;
  int depth_reader_depth = 16;
  int write_block_timeout_ms = 1000;  // longest a blocked write() waits [ms]
  int heartbeat_period_ms = 100;      // reliable writers' heartbeat [ms]

  void describe(config::Fields& f);
};

struct Config {
  RunConfig run;
  DdsConfig dds;

  void describe(config::Fields& f);
  // Cross-field and format checks the per-field limits cannot express; throws ConfigError.
  void validate() const;
};

// Where the configuration comes from, in the order it is applied.
struct ConfigSources {
  std::vector<std::string> files;      // --config FILE.yaml (repeatable)
  std::vector<std::string> overrides;  // --set a.b.c=value (repeatable)
  std::string dds_profile;             // --dds-profile (wins over files and --set)
};

// Embedded defaults, then FASTRTPS_DEFAULT_PROFILES_FILE, files, overrides; validated.
Config load_config(const ConfigSources& sources);
std::string to_yaml(Config config);
// Writes the effective config next to a run's outputs (creates the directory).
void save_config(const Config& config, const std::string& path);

}  // namespace navrl
