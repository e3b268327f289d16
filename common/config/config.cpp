#include "config/config.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "config/config_io.h"

namespace navrl {

void RunConfig::describe(config::Fields& f) {
  f.add("preset", preset, config::one_of({"fast", "thesis"}),
        "preset applied over the defaults: fast or thesis (also --preset)");
  f.add("run_id", run_id, config::any(), "prefix of every DDS topic; [A-Za-z0-9_-], 1-64 chars");
  f.add("seed", seed, config::range(0, 9.0e15), "root seed of every RNG");
  f.add("run_dir", run_dir, config::any(), "directory for the run's outputs");
}

void DdsConfig::describe(config::Fields& f) {
  f.add("domain_id", domain_id, config::range(0, 232), "DDS domain id");
  f.add("profile", profile, config::one_of_or_path({"local", "multihost", "builtin"}),
        "transport profile: local, multihost, builtin or an XML file");
  f.add("participant_profile", participant_profile, config::any(),
        "participant profile name in the XML (empty: the file's default)");
  f.add("discovery", discovery, config::any(),
        "host:port of a fast-discovery-server (empty: multicast discovery)");
  f.add("weights_max_bytes", weights_max_bytes, config::range(1024, 2147483647.0),
        "largest weights blob accepted [bytes]");
  f.add("experience_writer_depth", experience_writer_depth, config::range(1, 4096),
        "unacknowledged experience chunks per actor before write blocks");
  f.add("experience_reader_depth", experience_reader_depth, config::range(1, 65536),
        "experience chunks buffered by the learner");
  f.add("depth_writer_depth", depth_writer_depth, config::range(1, 1024),
        "depth frames kept by an actor's writer");
  f.add("depth_reader_depth", depth_reader_depth, config::range(1, 65536),
        "depth frames buffered by the learner");
  f.add("write_block_timeout_ms", write_block_timeout_ms, config::range(1, 600000),
        "longest a blocked write waits [ms]");
  f.add("heartbeat_period_ms", heartbeat_period_ms, config::range(10, 60000),
        "reliable writers' heartbeat period [ms]");
}

void SimConfig::describe(config::Fields& f) {
  using config::range;
  f.add("dynamics", dynamics, config::one_of({"rigid_body", "kinematic"}),
        "rigid_body (ODE + controller) or kinematic (thesis velocity override)");
  f.add("u_max_mps", u_max_mps, range(0.1, 10), "forward velocity at action 1 [m/s]");
  f.add("w_max_mps", w_max_mps, range(0.1, 5), "vertical velocity at action 1 [m/s]");
  f.add("r_max_radps", r_max_radps, range(0.1, 5), "yaw rate at action 1 [rad/s]");
  f.add("physics_dt_s", physics_dt_s, range(0.001, 0.01), "physics and control period [s]");
  f.add("substeps", substeps, range(1, 200), "physics steps per RL step");
  f.add("camera_width", camera_width, range(16, 1920), "depth image width [px]");
  f.add("camera_height", camera_height, range(9, 1080), "depth image height [px]");
  f.add("camera_hfov_rad", camera_hfov_rad, range(0.2, 3.0), "horizontal field of view [rad]");
  f.add("camera_min_range_m", camera_min_range_m, range(0.0, 5), "nearer reads 0 [m]");
  // uint16 millimetres (DepthFrame, datasets) hold at most 65.535 m.
  f.add("camera_max_range_m", camera_max_range_m, range(1, 65), "no return reads 1 [m]");
  f.add("camera_x_m", camera_x_m, range(-1, 1), "camera x in the body frame [m]");
  f.add("camera_z_m", camera_z_m, range(-1, 1), "camera z in the body frame [m]");
  f.add("camera_pitch_rad", camera_pitch_rad, range(-1.5, 1.5), "camera pitch, + down [rad]");
  f.add("normalize_position", normalize_position, "scale p_GB_B by X/16 (DESIGN.md §4)");
  f.add("state_action_noise_std", state_action_noise_std, range(0, 1),
        "multiplicative N(1, std) noise on states and actions");
  f.add("depth_noise_std", depth_noise_std, range(0, 1), "additive N(0, std) depth noise");
  f.add("level", level, range(0, 7), "curriculum level");
  f.add("layout", layout, config::any(),
        "fixed layout name (easy, medium, hard, hard-swapped, large) or YAML file");
  f.add("envs_dir", envs_dir, config::any(), "directory of the named layouts");
  f.add("spawn_z_min_m", spawn_z_min_m, range(0.2, 2.8), "lowest spawn/goal height [m]");
  f.add("spawn_z_max_m", spawn_z_max_m, range(0.2, 2.8), "highest spawn/goal height [m]");
}

void VaeConfig::describe(config::Fields& f) {
  using config::range;
  f.add("reconstruction", reconstruction, config::one_of({"mse", "bce"}),
        "pixel loss: mse or bce (thesis table 8.1)");
  f.add("depth_weighted", depth_weighted, "weight pixels by K_depth (thesis eq. 5.11)");
  f.add("edge", edge, "add the edge loss (Canny mask, MAE x k_edge)");
  f.add("alpha_depth", alpha_depth, range(0, 1000), "alpha of K_depth");
  f.add("k_edge", k_edge, range(0, 1e6), "weight of the edge loss");
  f.add("kl_weight", kl_weight, range(0, 100), "weight of the KL term");
  f.add("lr", lr, range(1e-7, 1), "Adam learning rate");
  f.add("batch_size", batch_size, range(1, 4096), "images per step");
  f.add("epochs", epochs, range(1, 100000), "passes over the training split");
  f.add("test_fraction", test_fraction, range(0.0, 0.9), "share of frames held out for test");
  f.add("max_memory_mb", max_memory_mb, range(16, 1048576),
        "largest dataset loaded into memory [MiB]");
  f.add("threads", threads, range(0, 1024), "libtorch threads for vae-train (0: all cores)");
}

void Config::describe(config::Fields& f) {
  f.section("run", run);
  f.section("dds", dds);
  f.section("sim", sim);
  f.section("vae", vae);
}

namespace {
bool valid_run_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

bool valid_host_port(const std::string& s) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size()) return false;
  const std::string port = s.substr(colon + 1);
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5) return false;
  const int p = std::stoi(port);
  return p >= 1 && p <= 65535;
}
}  // namespace

void Config::validate() const {
  using config::ConfigError;
  if (!valid_run_id(run.run_id)) {
    throw ConfigError("config error: key 'run.run_id': value '" + run.run_id +
                      "' is not allowed; expected 1-64 characters of [A-Za-z0-9_-]");
  }
  if (run.run_dir.empty()) {
    throw ConfigError(
        "config error: key 'run.run_dir': value '' is not allowed; expected a "
        "directory path");
  }
  if (!dds.discovery.empty() && !valid_host_port(dds.discovery)) {
    throw ConfigError("config error: key 'dds.discovery': value '" + dds.discovery +
                      "' is not allowed; expected host:port with port in [1, 65535]");
  }
  const bool named =
      dds.profile == "local" || dds.profile == "multihost" || dds.profile == "builtin";
  if (!named && !std::filesystem::is_regular_file(dds.profile)) {
    throw ConfigError("config error: key 'dds.profile': file '" + dds.profile +
                      "' does not exist; expected local, multihost, builtin or an existing "
                      "Fast DDS XML profiles file");
  }
  if (sim.spawn_z_min_m > sim.spawn_z_max_m) {
    throw ConfigError("config error: key 'sim.spawn_z_min_m': value '" +
                      std::to_string(sim.spawn_z_min_m) + "' is out of range; expected <= " +
                      "sim.spawn_z_max_m (" + std::to_string(sim.spawn_z_max_m) + ")");
  }
  if (sim.camera_min_range_m >= sim.camera_max_range_m) {
    throw ConfigError("config error: key 'sim.camera_min_range_m': value '" +
                      std::to_string(sim.camera_min_range_m) +
                      "' is out of range; expected < sim.camera_max_range_m");
  }
  if (dds.experience_reader_depth < dds.experience_writer_depth) {
    throw ConfigError("config error: key 'dds.experience_reader_depth': value '" +
                      std::to_string(dds.experience_reader_depth) +
                      "' is out of range; expected >= dds.experience_writer_depth (" +
                      std::to_string(dds.experience_writer_depth) + ")");
  }
}

namespace generated {
extern const std::string kPresetFastYaml;
extern const std::string kPresetThesisYaml;
}  // namespace generated

const std::string& preset_yaml(const std::string& name) {
  if (name == "fast") return generated::kPresetFastYaml;
  if (name == "thesis") return generated::kPresetThesisYaml;
  throw config::ConfigError("config error: preset '" + name +
                            "' is not allowed; expected one of fast, thesis");
}

namespace {
// Defaults, then the preset's YAML, then the user's sources (which may name another preset).
Config load_with_preset(const ConfigSources& sources, const std::string& preset) {
  Config cfg;
  config::Fields fields;
  cfg.describe(fields);
  config::apply_yaml_text(preset_yaml(preset), "preset '" + preset + "'", fields);
  cfg.run.preset = preset;
  // Fast DDS' own variable names a profiles file for every participant of the process.
  if (const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE"); env && *env) {
    cfg.dds.profile = env;
  }
  for (const std::string& file : sources.files) config::apply_yaml_file(file, fields);
  for (const std::string& o : sources.overrides) config::apply_override(o, fields);
  if (!sources.preset.empty()) config::apply_override("run.preset=" + sources.preset, fields);
  if (!sources.dds_profile.empty()) {
    config::apply_override("dds.profile=" + sources.dds_profile, fields);
  }
  return cfg;
}
}  // namespace

Config load_config(const ConfigSources& sources) {
  Config cfg = load_with_preset(sources, sources.preset.empty() ? "fast" : sources.preset);
  // A file or --set named another preset: start over from that preset's values, so
  // "run.preset: thesis" in a file means the same as --preset thesis.
  if (cfg.run.preset != (sources.preset.empty() ? "fast" : sources.preset)) {
    cfg = load_with_preset(sources, cfg.run.preset);
  }
  cfg.validate();
  return cfg;
}

std::string to_yaml(Config config) {
  config::Fields fields;
  config.describe(fields);
  return config::to_yaml(fields);
}

void save_config(const Config& config, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p);
  out << "# effective navrl configuration\n" << to_yaml(config);
  out.close();
  if (!out) throw std::runtime_error("cannot write config to '" + path + "'");
}

}  // namespace navrl
