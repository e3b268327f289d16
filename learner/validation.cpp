#include "learner/validation.h"

#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/app.h"
#include "util/json.h"
#include "util/sections.h"

namespace navrl::learner {

namespace fs = std::filesystem;

Validator::Validator(const Config& cfg, fs::path run_dir)
    : dir_(run_dir / "validation"),
      best_path_(run_dir / "checkpoints" / "best.ckpt"),
      every_(cfg.learner.validate_every),
      episodes_(cfg.learner.validate_episodes),
      nice_(cfg.learner.validate_nice),
      levels_(parse_levels(cfg.learner.validate_levels).value_or(std::vector<int>{})),
      seed_(cfg.learner.validate_seed),
      wall_fraction_(cfg.sim.wall_fraction),
      wall_to_side_m_(cfg.sim.wall_opening_to_side_m),
      wall_off_line_m_(cfg.sim.wall_opening_off_line_m) {
  // The run's worlds: without caps, with them, or both when only part of the episodes has them.
  if (cfg.sim.obstacle_cap_m <= 0) {
    caps_ = {0.0};
  } else if (cfg.sim.obstacle_cap_fraction >= 1) {
    caps_ = {cfg.sim.obstacle_cap_m};
  } else {
    caps_ = {0.0, cfg.sim.obstacle_cap_m};
  }
}

namespace {

// The cap as eval's --obstacle-cap reads it back exactly (digits = 17), or for file names and
// the log (6 significant digits: 0.3, not 0.29999999999999999).
std::string cap_text(double cap_m, int digits = 6) {
  std::ostringstream s;
  s << std::setprecision(digits) << cap_m;
  return s.str();
}

}  // namespace

std::string Validator::json_of(std::uint64_t iteration, std::size_t pass) const {
  const std::string suffix = caps_[pass] > 0 ? "_cap" + cap_text(caps_[pass]) : "";
  return (dir_ / ("it" + std::to_string(iteration) + suffix + ".json")).string();
}

Validator::~Validator() = default;  // ChildProcess terminates a running child

bool Validator::due(std::uint64_t iteration) {
  if (!enabled() || iteration == 0 || iteration % static_cast<std::uint64_t>(every_) != 0) {
    return false;
  }
  if (!child_) return true;
  ++skipped_;
  const double running_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  std::cerr << "learner: validation of iteration " << iteration << " skipped: the round of "
            << "iteration " << running_iteration_ << " is still running after " << std::fixed
            << std::setprecision(0) << running_s << " s (" << skipped_
            << " skipped so far; raise learner.validate_every or lower "
            << "learner.validate_episodes)\n";
  return false;
}

void Validator::start(std::uint64_t iteration, const nets::PolicyFile& candidate) {
  fs::create_directories(dir_);
  write_file_atomic((dir_ / "candidate.ckpt").string(), nets::encode_policy_file(candidate));
  running_iteration_ = iteration;
  started_ = std::chrono::steady_clock::now();
  pass_ = 0;
  pass_rates_.clear();
  start_pass();
}

void Validator::start_pass() {
  std::string layouts;
  for (const int l : levels_) layouts += (layouts.empty() ? "level" : ",level") + std::to_string(l);
  const double cap = caps_[pass_];
  std::vector<std::string> argv{cli::self_executable(),
                                "eval",
                                "--checkpoint",
                                (dir_ / "candidate.ckpt").string(),
                                "--layouts",
                                layouts,
                                "--episodes",
                                std::to_string(episodes_),
                                "--seed",
                                std::to_string(seed_),
                                "--workers",
                                "1",
                                "--no-baseline",
                                "-o",
                                (dir_ / (cap > 0 ? "round_cap" + cap_text(cap) : "round")).string(),
                                "--json",
                                json_of(running_iteration_, pass_)};
  if (cap > 0) argv.insert(argv.end(), {"--obstacle-cap", cap_text(cap, 17)});
  // The run's share of wall worlds, drawn per world as in training.
  if (wall_fraction_ > 0) {
    argv.insert(argv.end(), {"--set", "sim.wall_fraction=" + cap_text(wall_fraction_, 17), "--set",
                             "sim.wall_opening_to_side_m=" + cap_text(wall_to_side_m_, 17), "--set",
                             "sim.wall_opening_off_line_m=" + cap_text(wall_off_line_m_, 17)});
  }
  SpawnOptions o;
  o.log_file = (dir_ / "eval.log").string();
  o.nice = nice_;
  child_ = std::make_unique<ChildProcess>(argv, o);
}

std::optional<ValidationResult> Validator::poll() {
  if (!child_) return std::nullopt;
  const std::optional<int> code = child_->wait(std::chrono::milliseconds(0));
  if (!code) return std::nullopt;
  child_.reset();
  const std::string json = json_of(running_iteration_, pass_);
  if (*code != 0) {
    std::cerr << "learner: validation of iteration " << running_iteration_ << " failed (exit "
              << *code << "); see " << (dir_ / "eval.log").string() << "\n";
    return std::nullopt;
  }
  for (const int l : levels_) {
    const std::optional<double> rate =
        read_json_number(json, {"level" + std::to_string(l), "goal_reached_rate"});
    if (!rate) {
      std::cerr << "learner: validation of iteration " << running_iteration_ << ": " << json
                << " has no goal_reached_rate for level" << l << "\n";
      return std::nullopt;
    }
    pass_rates_.push_back(*rate);
  }
  if (++pass_ < caps_.size()) {  // the same candidate in the next pass' worlds
    start_pass();
    return std::nullopt;
  }
  ValidationResult r;
  r.iteration = running_iteration_;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  r.level_rates = pass_rates_;
  for (const double rate : r.level_rates)
    r.score += rate / static_cast<double>(r.level_rates.size());
  if (r.score > best_score_) {
    best_score_ = r.score;
    best_iteration_ = r.iteration;
    fs::copy_file(dir_ / "candidate.ckpt", best_path_.string() + ".tmp",
                  fs::copy_options::overwrite_existing);
    fs::rename(best_path_.string() + ".tmp", best_path_);
    r.best = true;
  }
  std::cerr << std::fixed << std::setprecision(3) << "learner: validation of iteration "
            << r.iteration << ": goal reached " << r.score << " (";
  for (std::size_t i = 0; i < r.level_rates.size(); ++i) {
    const double cap = caps_[i / levels_.size()];
    std::cerr << (i ? ", " : "") << "level " << levels_[i % levels_.size()]
              << (cap > 0 ? " capped " + cap_text(cap) + " m" : "") << " " << r.level_rates[i];
  }
  std::cerr << "; " << episodes_ << " episodes each, " << std::setprecision(0) << r.seconds << " s)"
            << (r.best ? ", the best so far: checkpoints/best.ckpt" : "") << "\n";
  return r;
}

}  // namespace navrl::learner
