#include "config/resume.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <ostream>

#include "config/config_io.h"

namespace navrl {
namespace {

// Walks the nested maps of `now` beside `defaults` and `saved`: a leaf that `now` leaves at
// its default takes the saved value when that differs.
void merge(YAML::Node now, const YAML::Node& defaults, const YAML::Node& saved,
           const std::string& prefix, std::vector<std::string>& restored) {
  for (auto it = now.begin(); it != now.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    YAML::Node value = it->second;
    const YAML::Node def = defaults ? defaults[key] : YAML::Node();
    const YAML::Node old = saved ? saved[key] : YAML::Node();
    if (!old) continue;  // a key newer than the saved file: keep the current value
    if (value.IsMap()) {
      merge(value, def, old, path, restored);
      continue;
    }
    const bool left_at_default = def && YAML::Dump(def) == YAML::Dump(value);
    if (left_at_default && YAML::Dump(old) != YAML::Dump(value)) {
      now[key] = old;
      restored.push_back(path + ": " + YAML::Dump(old));
    }
  }
}

}  // namespace

Config merge_saved_config(const Config& current, const std::string& saved_path,
                          std::vector<std::string>* restored) {
  YAML::Node saved;
  try {
    saved = YAML::LoadFile(saved_path);
  } catch (const YAML::Exception& e) {
    throw config::ConfigError("cannot read the run's saved configuration '" + saved_path +
                              "': " + e.what());
  }
  ConfigSources preset_only;
  preset_only.preset = current.run.preset;
  const YAML::Node defaults = YAML::Load(to_yaml(load_config(preset_only)));
  YAML::Node now = YAML::Load(to_yaml(current));
  std::vector<std::string> keys;
  merge(now, defaults, saved, "", keys);
  if (restored) *restored = keys;
  if (keys.empty()) return current;
  // The merged document over the current values, then the usual checks.
  Config merged = current;
  config::Fields fields;
  merged.describe(fields);
  config::apply_yaml_text(YAML::Dump(now), "the merged configuration of '" + saved_path + "'",
                          fields);
  merged.validate();
  return merged;
}

Config resume_run_config(const Config& current, const std::string& who, std::ostream& log) {
  const std::filesystem::path saved = std::filesystem::path(current.run.run_dir) / "config.yaml";
  if (!std::filesystem::exists(saved)) return current;
  std::vector<std::string> restored;
  Config merged = merge_saved_config(current, saved.string(), &restored);
  log << who << ": --resume keeps " << restored.size() << " setting(s) of " << saved.string()
      << " that this command line leaves at their defaults";
  for (const std::string& r : restored) log << "\n  " << r;
  log << "\n";
  return merged;
}

}  // namespace navrl
