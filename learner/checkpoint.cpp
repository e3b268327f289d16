#include "learner/checkpoint.h"

#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "util/sections.h"

namespace navrl::learner {

namespace {

constexpr int kMaxLevel = 7;  // passed_<level>_* keys are looked for up to this level

std::string counters_text(const LearnerCounters& c) {
  // Sorted keys (std::map), hexfloat values: exact, and the format every checkpoint so far
  // used, so older checkpoints still resume.
  std::map<std::string, double> m = {
      {"iteration", static_cast<double>(c.iteration)},
      {"policy_version", static_cast<double>(c.policy_version)},
      {"encoder_version", static_cast<double>(c.encoder_version)},
      {"env_steps", static_cast<double>(c.env_steps)},
      {"episodes", static_cast<double>(c.episodes)},
      {"level", static_cast<double>(c.level)},
      {"wall_s", c.wall_s},
      {"vae_rounds", static_cast<double>(c.vae_rounds)},
      {"frames_seen", static_cast<double>(c.frames_seen)},
      {"reservoir_count", static_cast<double>(c.reservoir_count)},
      {"reservoir_range_mm", static_cast<double>(c.reservoir_range_mm)},
      {"vae_round_pending", c.vae_round_pending ? 1.0 : 0.0},
      {"policy_encoder_version", static_cast<double>(c.policy_encoder_version)},
      {"best_validation", c.best_validation},
      {"best_validation_iteration", static_cast<double>(c.best_validation_iteration)}};
  for (const auto& [level, at] : c.passed) {
    m["passed_" + std::to_string(level) + "_wall_s"] = at.wall_s;
    m["passed_" + std::to_string(level) + "_env_steps"] = at.env_steps;
  }
  std::ostringstream os;
  os << std::hexfloat;
  for (const auto& [k, v] : m) os << k << ' ' << v << '\n';
  return os.str();
}

LearnerCounters parse_counters(const std::string& text, const std::string& what) {
  std::map<std::string, double> m;
  std::istringstream is(text);
  std::string k, v;
  while (is >> k >> v) {
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (end == v.c_str() || *end != '\0') {
      throw std::runtime_error(what + ": counter '" + k + "' has the value '" + v +
                               "', expected a number");
    }
    m[k] = x;
  }
  auto get = [&](const std::string& key) {
    const auto it = m.find(key);
    if (it == m.end()) throw std::runtime_error(what + ": counters lack '" + key + "'");
    return it->second;
  };
  LearnerCounters c;
  c.iteration = static_cast<std::uint64_t>(get("iteration"));
  c.policy_version = static_cast<std::uint64_t>(get("policy_version"));
  c.encoder_version = static_cast<std::uint64_t>(get("encoder_version"));
  c.env_steps = static_cast<std::uint64_t>(get("env_steps"));
  c.episodes = static_cast<std::uint64_t>(get("episodes"));
  c.level = static_cast<int>(get("level"));
  c.wall_s = get("wall_s");
  c.vae_rounds = static_cast<std::uint64_t>(get("vae_rounds"));
  c.frames_seen = static_cast<std::uint64_t>(get("frames_seen"));
  c.reservoir_count = static_cast<std::size_t>(get("reservoir_count"));
  c.reservoir_range_mm = static_cast<std::uint16_t>(get("reservoir_range_mm"));
  c.vae_round_pending = get("vae_round_pending") != 0;
  // Added later: checkpoints before them lack these counters.
  auto get_or = [&](const std::string& key, double fallback) {
    const auto it = m.find(key);
    return it == m.end() ? fallback : it->second;
  };
  c.policy_encoder_version = static_cast<std::uint64_t>(
      get_or("policy_encoder_version", static_cast<double>(c.encoder_version)));
  c.best_validation = get_or("best_validation", -1);
  c.best_validation_iteration = static_cast<std::uint64_t>(get_or("best_validation_iteration", 0));
  for (int level = 0; level <= kMaxLevel; ++level) {
    const std::string p = "passed_" + std::to_string(level);
    if (m.count(p + "_wall_s")) c.passed[level] = {get(p + "_wall_s"), get(p + "_env_steps")};
  }
  return c;
}

}  // namespace

std::vector<std::uint8_t> encode_checkpoint(const LearnerCheckpoint& c) {
  Sections s = {{"ppo", c.ppo},
                {"vae", c.vae},
                {"counters", to_bytes(counters_text(c.counters))},
                {"rng", to_bytes(c.rng)},
                {"torch_rng", c.torch_rng},
                {"reservoir", c.reservoir},
                {"episode_window", to_bytes(c.episode_window)},
                {"curriculum", to_bytes(c.curriculum)},
                {"config", to_bytes(c.config_yaml)}};
  if (!c.policy_vae.empty()) s["policy_vae"] = c.policy_vae;
  return pack_sections(s);
}

LearnerCheckpoint decode_checkpoint(const std::vector<std::uint8_t>& bytes,
                                    const std::string& what) {
  const Sections s = unpack_sections(bytes, what);
  LearnerCheckpoint c;
  c.ppo = section(s, "ppo", what);
  c.vae = section(s, "vae", what);
  if (const auto it = s.find("policy_vae"); it != s.end()) c.policy_vae = it->second;
  c.counters = parse_counters(to_text(section(s, "counters", what)), what);
  c.rng = to_text(section(s, "rng", what));
  c.torch_rng = section(s, "torch_rng", what);
  c.reservoir = section(s, "reservoir", what);
  c.episode_window = to_text(section(s, "episode_window", what));
  c.curriculum = to_text(section(s, "curriculum", what));
  c.config_yaml = to_text(section(s, "config", what));
  return c;
}

void write_checkpoint(const std::string& path, const LearnerCheckpoint& c) {
  write_file_atomic(path, encode_checkpoint(c));
}

LearnerCheckpoint read_checkpoint(const std::string& path) {
  return decode_checkpoint(read_file(path), path);
}

}  // namespace navrl::learner
