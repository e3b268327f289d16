// `navrl eval` (thesis §7.2): a checkpoint's policy on evaluation layouts, deterministically,
// for N episodes each, spread over worker processes; the noise studies of §7.2.2-7.2.3;
// tables (Markdown + CSV), JSON, top-down trajectory PNGs and one report.md; `--compare A B`
// with confidence intervals; `--replay LAYOUT:K` draws one episode as a strip of depth,
// VAE reconstruction and top-down position (thesis figure 7.16 style).
#include "actors/eval_command.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "actors/ceres_planner.h"
#include "actors/env.h"
#include "actors/env_pool.h"
#include "actors/evaluator.h"
#include "actors/topdown.h"
#include "cli/app.h"
#include "nets/encoder_inference.h"
#include "nets/vae_inference.h"
#include "plot/plot.h"
#include "sim/solvability.h"
#include "util/duration.h"
#include "util/hash.h"
#include "util/json.h"
#include "util/sections.h"
#include "util/stop.h"
#include "util/subprocess.h"

namespace navrl::actors {
namespace {

namespace fs = std::filesystem;

struct EvalOptions {
  std::string checkpoint;
  std::vector<std::string> layouts{"easy", "medium", "hard", "hard-swapped", "large"};
  std::vector<std::string> studies{"nominal"};
  int episodes = 1000;
  int workers = 0;  // 0: one per core
  int batch = 16;
  double jitter = 1.0;
  std::int64_t seed = 1;
  std::string out_dir = "runs/eval";
  std::string json;
  std::vector<std::string> compare;
  std::string replay;
  // Who flies: "" = the checkpoint's policy, "straight" (scripted straight-to-goal) or
  // "ceres" (the model-based planner, actors/ceres_planner.h). --straight = --planner straight.
  std::string planner;
  bool straight = false;
  // Run beside every layout on the nominal study's episodes (straight, ceres); --no-baseline
  // clears the list.
  std::vector<std::string> baselines{"straight"};
  bool baseline = true;
  std::string obstacle_height;  // "" keeps the run's sim.obstacle_height; auto|asset|ceiling
  // The evaluated worlds' sim.obstacle_cap_m, whatever the run's; < 0: this command line's
  // (--set sim.obstacle_cap_m, default 0).
  double obstacle_cap_m = -1;
  // Fly the policy symmetrised, (pi(o) + S pi(M o)) / 2 (make_policy_controller), or the
  // network alone; neither: as the checkpoint's policy.symmetric says.
  bool symmetric = false, no_symmetric = false;
  std::string config_file;  // the parent's effective config, for the workers
};

struct WorkerOptions {
  EvalOptions eval;
  std::string layout, study, out;
  int first = 0, count = 0;
};

// Thesis §7.2.2: multiplicative N(1, 0.2) on states and actions; §7.2.3: additive N(0, 0.05)
// on depth plus the state/action noise. sensor_noise: the stereo camera model of
// sim/depth_sensor.h (its sim.stereo_* settings) plus the same state/action noise.
SimConfig study_sim(SimConfig sim, const std::string& study, const std::string& layout,
                    double jitter) {
  sim.depth_noise = "none";
  sim.depth_noise_std = 0;
  if (study == "nominal" || study == "mirrored") {
    sim.state_action_noise_std = 0;
    sim.mirror_world = study == "mirrored";
  } else if (study == "state_noise") {
    sim.state_action_noise_std = 0.2;
  } else if (study == "depth_noise") {
    sim.state_action_noise_std = 0.2;
    sim.depth_noise = "gaussian";
    sim.depth_noise_std = 0.05;
  } else if (study == "sensor_noise") {
    sim.state_action_noise_std = 0.2;
    sim.depth_noise = "stereo";
  } else {
    throw std::runtime_error(
        "eval: unknown study '" + study +
        "'; expected nominal, mirrored, state_noise, depth_noise or sensor_noise");
  }
  if (layout.rfind("level", 0) == 0 && layout.size() == 6 && std::isdigit(layout[5])) {
    sim.layout.clear();
    sim.level = layout[5] - '0';
  } else {
    sim.layout = layout;
  }
  sim.layout_jitter_m = jitter;
  return sim;
}

std::uint64_t layout_seed(std::int64_t seed, const std::string& layout) {
  // Same seeds for a layout whatever else is evaluated (studies and --compare share them).
  return mix_seed(static_cast<std::uint64_t>(seed), crc32_update(0, layout.data(), layout.size()),
                  0);
}

// A name for output files of `layout`: a built-in name or levelN as it is, a YAML path as
// its stem with characters outside [A-Za-z0-9._-] replaced; a stem that two layouts of the
// run share gets the layout's position appended. Any path, relative or absolute, works.
std::string file_name(const std::string& layout, const std::vector<std::string>& all) {
  auto stem = [](const std::string& l) {
    std::string n = l.find('/') == std::string::npos && fs::path(l).extension() != ".yaml"
                        ? l
                        : fs::path(l).stem().string();
    for (char& c : n) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
    }
    return n.empty() ? std::string("layout") : n;
  };
  const std::string mine = stem(layout);
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i] != layout && stem(all[i]) == mine) {
      const auto at = std::find(all.begin(), all.end(), layout) - all.begin();
      return mine + "-" + std::to_string(at);
    }
  }
  return mine;
}

struct Loaded {
  EvalPolicy policy;
  SimConfig sim;
};

bool scripted(const EvalOptions& o) { return !o.planner.empty(); }

std::string controller_label(const std::string& planner) {
  return planner == "straight" ? "scripted straight-to-goal"
         : planner == "ceres"  ? "Ceres receding-horizon planner"
                               : planner;
}

// Whether the checkpoint's policy flies symmetrised: --symmetric / --no-symmetric, else its
// run's policy.symmetric.
bool flies_symmetric(const EvalOptions& o, const Loaded& l) {
  return !scripted(o) && (o.symmetric || (!o.no_symmetric && l.policy.config.policy.symmetric));
}

Loaded load(const EvalOptions& o, const Config& cfg, const std::string& checkpoint) {
  Loaded l;
  if (scripted(o)) {
    // Planners fly the checkpoint's worlds when one is given (the baselines beside a
    // policy's results), else the configured ones.
    l.sim = checkpoint.empty() ? cfg.sim : load_eval_policy(checkpoint).config.sim;
  } else {
    if (checkpoint.empty()) {
      throw std::runtime_error(
          "eval: give --checkpoint RUN/checkpoints/latest.ckpt (or --straight)");
    }
    l.policy = load_eval_policy(checkpoint);
    l.sim = l.policy.config.sim;
    // Refused here, before any worker starts, on a CPU without bf16.
    nets::encoder_precision(cfg.actor.encoder_precision);
  }
  // Both obstacle-height variants of the same worlds, whatever the run was trained on.
  if (!o.obstacle_height.empty()) l.sim.obstacle_height = o.obstacle_height;
  // The caps describe the evaluated world, not the policy: every episode has the same.
  l.sim.obstacle_cap_m = o.obstacle_cap_m >= 0 ? o.obstacle_cap_m : cfg.sim.obstacle_cap_m;
  l.sim.obstacle_cap_fraction = 1;
  // So do the walls of random worlds (sim.wall_fraction): the command line's.
  l.sim.wall_fraction = cfg.sim.wall_fraction;
  l.sim.wall_opening_to_side_m = cfg.sim.wall_opening_to_side_m;
  l.sim.wall_opening_off_line_m = cfg.sim.wall_opening_off_line_m;
  // The sensor describes the study, not the policy: the stereo parameters and the latency
  // come from this command line (--set sim.stereo_*=...), the model from the study.
  l.sim.stereo_edge_jump = cfg.sim.stereo_edge_jump;
  l.sim.stereo_edge_dropout = cfg.sim.stereo_edge_dropout;
  l.sim.stereo_range_k = cfg.sim.stereo_range_k;
  l.sim.stereo_inverse_depth_step = cfg.sim.stereo_inverse_depth_step;
  l.sim.stereo_speckle = cfg.sim.stereo_speckle;
  l.sim.stereo_dropout = cfg.sim.stereo_dropout;
  l.sim.stereo_holes = cfg.sim.stereo_holes;
  l.sim.stereo_hole_radius = cfg.sim.stereo_hole_radius;
  l.sim.stereo_no_return = cfg.sim.stereo_no_return;
  l.sim.depth_latency_steps = cfg.sim.depth_latency_steps;
  return l;
}

std::unique_ptr<EvalController> controller(const EvalOptions& o, const Config& cfg, const Loaded& l,
                                           const SimConfig& sim) {
  if (o.planner == "straight") return make_straight_controller();
  if (o.planner == "ceres") return make_ceres_planner(make_env_params(sim), cfg.planner);
  // The encoder's arithmetic is this machine's (--set actor.encoder_precision), not the run's.
  return make_policy_controller(l.policy, l.sim.camera_height, l.sim.camera_width,
                                nets::encoder_precision(cfg.actor.encoder_precision),
                                flies_symmetric(o, l));
}

// --straight is --planner straight.
EvalOptions normalised(EvalOptions o) {
  if (o.symmetric && o.no_symmetric) {
    throw std::runtime_error("eval: --symmetric and --no-symmetric exclude each other");
  }
  if (o.straight) {
    if (!o.planner.empty() && o.planner != "straight") {
      throw std::runtime_error("eval: --straight and --planner " + o.planner +
                               " exclude each other");
    }
    o.planner = "straight";
  }
  for (const std::string& b : o.baselines) {
    if (b != "straight" && b != "ceres") {
      throw std::runtime_error("eval: unknown baseline '" + b + "'; expected straight or ceres");
    }
  }
  return o;
}

int run_worker(const Config& cfg, WorkerOptions w) {
  w.eval = normalised(w.eval);
  const Loaded l = load(w.eval, cfg, w.eval.checkpoint);
  const SimConfig sim = study_sim(l.sim, w.study, w.layout, w.eval.jitter);
  auto ctl = controller(w.eval, cfg, l, sim);
  const auto results =
      run_episodes(sim, *ctl, w.first, w.count, layout_seed(w.eval.seed, w.layout), w.eval.batch);
  std::ofstream out(w.out);
  for (const EpisodeResult& r : results) out << episode_to_line(r) << '\n';
  out.close();
  return out ? 0 : 1;
}

std::vector<std::string> worker_args(const EvalOptions& o, const std::string& checkpoint) {
  std::vector<std::string> a;
  if (scripted(o)) a.insert(a.end(), {"--planner", o.planner});
  if (!checkpoint.empty()) a.insert(a.end(), {"--checkpoint", checkpoint});
  a.insert(a.end(), {"--seed", std::to_string(o.seed), "--jitter", std::to_string(o.jitter),
                     "--batch", std::to_string(o.batch)});
  if (!o.obstacle_height.empty()) a.insert(a.end(), {"--obstacle-height", o.obstacle_height});
  if (o.symmetric) a.push_back("--symmetric");
  if (o.no_symmetric) a.push_back("--no-symmetric");
  if (o.obstacle_cap_m > 0) {
    std::ostringstream cap;
    cap << std::setprecision(17) << o.obstacle_cap_m;
    a.insert(a.end(), {"--obstacle-cap", cap.str()});
  }
  // The parent's --config/--set (the scripted policy's worlds come from them).
  if (!o.config_file.empty()) a.insert(a.end(), {"--config", o.config_file});
  return a;
}

// Episodes of one (checkpoint, study, layout), split over worker processes.
std::vector<EpisodeResult> evaluate(const EvalOptions& o, const std::string& checkpoint,
                                    const std::string& study, const std::string& layout,
                                    const fs::path& tmp, int workers) {
  const int k = std::max(1, std::min(workers, o.episodes));
  std::vector<std::unique_ptr<ChildProcess>> procs;
  std::vector<std::string> parts;
  for (int i = 0; i < k; ++i) {
    const int first = i * o.episodes / k, last = (i + 1) * o.episodes / k;
    parts.push_back(
        (tmp / (study + "_" + file_name(layout, o.layouts) + "_" + std::to_string(i) + ".txt"))
            .string());
    std::vector<std::string> argv{cli::self_executable(),
                                  "eval-worker",
                                  "--layout",
                                  layout,
                                  "--study",
                                  study,
                                  "--first",
                                  std::to_string(first),
                                  "--count",
                                  std::to_string(last - first),
                                  "--out",
                                  parts.back()};
    const auto extra = worker_args(o, checkpoint);
    argv.insert(argv.end(), extra.begin(), extra.end());
    SpawnOptions s;
    s.log_file = parts.back() + ".log";
    procs.push_back(std::make_unique<ChildProcess>(argv, s));
  }
  std::vector<EpisodeResult> all;
  for (int i = 0; i < k; ++i) {
    std::optional<int> code;
    while (!(code = procs[static_cast<std::size_t>(i)]->wait(std::chrono::milliseconds(200)))) {
      if (stop_requested()) throw std::runtime_error("eval: interrupted");
    }
    if (*code != 0) {
      std::ifstream log(parts[static_cast<std::size_t>(i)] + ".log");
      std::string text((std::istreambuf_iterator<char>(log)), {});
      throw std::runtime_error("eval: worker for " + layout + " failed (exit " +
                               std::to_string(*code) +
                               "): " + text.substr(text.size() > 600 ? text.size() - 600 : 0));
    }
    std::ifstream in(parts[static_cast<std::size_t>(i)]);
    std::string line;
    while (std::getline(in, line)) all.push_back(episode_from_line(line));
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  return all;
}

// Wilson score interval (95 %) of k successes in n.
std::pair<double, double> wilson(int k, int n) {
  if (n == 0) return {0, 0};
  const double z = 1.96, p = static_cast<double>(k) / n;
  const double d = 1 + z * z / n, c = (p + z * z / (2 * n)) / d;
  const double h = z * std::sqrt(p * (1 - p) / n + z * z / (4.0 * n * n)) / d;
  return {std::max(0.0, c - h), std::min(1.0, c + h)};
}

// The thesis' timeout rate ("success") for a layout and study (tables 7.3-7.5, figures
// 7.17 and 7.19; large: the policy trained on levels 6-7), or NaN where it reports none.
double thesis_timeout_rate(const std::string& study, const std::string& layout) {
  static const std::map<std::string, std::map<std::string, double>> table = {
      {"nominal",
       {{"easy", 0.979},
        {"medium", 0.965},
        {"hard", 0.770},
        {"hard-swapped", 0.986},
        {"large", 0.857}}},
      {"state_noise",
       {{"easy", 0.987}, {"medium", 0.959}, {"hard", 0.754}, {"hard-swapped", 0.798}}},
      {"depth_noise", {{"hard-swapped", 0.310}}}};
  const auto st = table.find(study);
  if (st == table.end()) return std::nan("");
  const auto it = st->second.find(layout);
  return it == st->second.end() ? std::nan("") : it->second;
}

struct Row {
  std::string layout;
  double thesis_timeout_rate = std::nan("");
  int obstacles = 0;
  double space_per_obstacle = 0;  // m^2 per obstacle over (X - 12) * Y (thesis table 7.2)
  int episodes = 0, timeouts = 0, collisions = 0, out_of_bounds = 0, goal_reached = 0;
  double mean_time_to_goal_s = 0, mean_path_length_m = 0;
  // How much of the success is navigation: the straight-to-goal baseline's goal-reached rate
  // on the same episodes, and the shortest collision-free path of the collision body from the
  // layout's nominal spawn to its goal (sim/solvability.h; NaN: not computed, levels).
  double straight_goal_rate = std::nan("");
  double shortest_path_m = std::nan("");
  // The model-based baseline beside it (NaN: not run), and what each costs per step.
  double planner_goal_rate = std::nan("");
  double planner_ms_per_step = std::nan("");
  double act_ms_per_step = std::nan("");  // this row's controller [ms per env step]
  // What the collisions hit and from where (EpisodeResult::collision_*): out of the camera's
  // view; by the direction of the nearest surface (above or below: elevation beyond 45 deg;
  // else ahead: bearing within 45 deg, behind: beyond 135 deg, or beside); and by what it was.
  int collisions_unseen = 0;
  std::array<int, 4> collisions_by_direction{};  // ahead, beside, behind, above or below
  std::map<std::string, int> collisions_by_surface;
  double rate(int n) const { return episodes ? static_cast<double>(n) / episodes : 0.0; }
};

Row summarize(const std::string& layout, const SimConfig& sim,
              const std::vector<EpisodeResult>& results) {
  Row r;
  r.layout = layout;
  const EnvParams params = make_env_params(sim);
  sim::WorldLayout w = params.layout;
  if (!params.fixed_layout) {
    std::mt19937_64 rng(1);
    w = sim::generate_level(params.level, rng, params.curriculum);
  }
  r.obstacles = static_cast<int>(w.obstacles.size());
  r.space_per_obstacle = r.obstacles ? (w.size_x_m - 12.0) * w.size_y_m / r.obstacles : 0.0;
  int reached = 0;
  double act_ms = 0;
  long steps = 0;
  for (const EpisodeResult& e : results) {
    ++r.episodes;
    act_ms += e.act_ms;
    steps += e.length_steps;
    r.timeouts += e.outcome == sim::Outcome::kTimeout;
    r.collisions += e.outcome == sim::Outcome::kCollision;
    r.out_of_bounds += e.outcome == sim::Outcome::kOutOfBounds;
    r.goal_reached += e.goal_reached;
    if (e.outcome == sim::Outcome::kCollision) {
      r.collisions_unseen += !e.collision_seen;
      const double b = std::abs(e.collision_bearing_rad);
      const double quarter = std::acos(-1.0) / 4;
      const int dir = std::abs(e.collision_elevation_rad) > quarter ? 3
                      : b <= quarter                                ? 0
                      : b <= 3 * quarter                            ? 1
                                                                    : 2;
      ++r.collisions_by_direction[static_cast<std::size_t>(dir)];
      ++r.collisions_by_surface[e.collision_with];
    }
    r.mean_path_length_m += e.path_length_m;
    if (e.time_to_goal_s >= 0) {
      r.mean_time_to_goal_s += e.time_to_goal_s;
      ++reached;
    }
  }
  if (r.episodes) r.mean_path_length_m /= r.episodes;
  if (steps > 0) r.act_ms_per_step = act_ms / static_cast<double>(steps);
  r.mean_time_to_goal_s = reached ? r.mean_time_to_goal_s / reached : std::nan("");
  return r;
}

const char* kHeader[] = {"layout",
                         "obstacles",
                         "space per obstacle [m^2]",
                         "episodes",
                         "timeouts",
                         "collisions",
                         "out of bounds",
                         "timeout rate [%] (95 % CI)",
                         "thesis timeout rate [%]",
                         "goal reached [%] (95 % CI)",
                         "mean time to goal [s]",
                         "mean path length [m]",
                         "straight baseline goal reached [%]",
                         "ceres planner goal reached [%]",
                         "shortest path [m]",
                         "act [ms/step]",
                         "ceres planner [ms/step]"};

std::vector<std::string> cells(const Row& r) {
  auto f = [](double v, int digits) {
    if (std::isnan(v)) return std::string("-");
    std::ostringstream os;
    os << std::fixed << std::setprecision(digits) << v;
    return os.str();
  };
  auto with_ci = [&](int k, int n) {  // "97.9 [96.8, 98.6]" in percent
    const auto [lo, hi] = wilson(k, n);
    return f(100.0 * (n ? static_cast<double>(k) / n : 0.0), 1) + " [" + f(100 * lo, 1) + ", " +
           f(100 * hi, 1) + "]";
  };
  return {r.layout,
          std::to_string(r.obstacles),
          r.obstacles ? f(r.space_per_obstacle, 2) : "-",
          std::to_string(r.episodes),
          std::to_string(r.timeouts),
          std::to_string(r.collisions),
          std::to_string(r.out_of_bounds),
          with_ci(r.timeouts, r.episodes),
          f(100 * r.thesis_timeout_rate, 1),
          with_ci(r.goal_reached, r.episodes),
          f(r.mean_time_to_goal_s, 2),
          f(r.mean_path_length_m, 2),
          f(100 * r.straight_goal_rate, 1),
          f(100 * r.planner_goal_rate, 1),
          f(r.shortest_path_m, 2),
          f(r.act_ms_per_step, 3),
          f(r.planner_ms_per_step, 3)};
}

std::string markdown_table(const std::vector<Row>& rows) {
  std::ostringstream md;
  md << "|";
  for (const char* h : kHeader) md << ' ' << h << " |";
  md << "\n|";
  for (std::size_t i = 0; i < std::size(kHeader); ++i) md << (i == 0 ? "---|" : "---:|");
  md << "\n";
  for (const Row& r : rows) {
    md << "|";
    for (const std::string& c : cells(r)) md << ' ' << c << " |";
    md << "\n";
  }
  return md.str();
}

void write_csv(const fs::path& path, const std::vector<Row>& rows) {
  // RFC 4180: a cell with a comma (the intervals) is quoted.
  auto cell = [](const std::string& c) {
    return c.find(',') == std::string::npos ? c : "\"" + c + "\"";
  };
  std::ofstream csv(path);
  for (std::size_t i = 0; i < std::size(kHeader); ++i) csv << (i ? "," : "") << cell(kHeader[i]);
  csv << "\n";
  for (const Row& r : rows) {
    const auto c = cells(r);
    for (std::size_t i = 0; i < c.size(); ++i) csv << (i ? "," : "") << cell(c[i]);
    csv << "\n";
  }
}

JsonObject surface_counts(const Row& r) {
  JsonObject j;
  for (const auto& [what, n] : r.collisions_by_surface) j.add(what, n);
  return j;
}

// The collisions of each row, split by where the hit surface was: what a policy that
// remembered what it saw (issue #18's GRU) could avoid is what it no longer sees.
std::string collision_table(const std::vector<Row>& rows) {
  std::ostringstream md;
  md << "| layout | collisions | outside the camera's view | ahead (bearing <= 45 deg) | beside | "
        "behind (> 135 deg) | above or below (elevation > 45 deg) | hit |\n"
        "|---|---:|---:|---:|---:|---:|---:|---|\n";
  for (const Row& r : rows) {
    std::string hit;
    for (const auto& [what, n] : r.collisions_by_surface) {
      hit += (hit.empty() ? "" : ", ") + what + " " + std::to_string(n);
    }
    md << "| " << r.layout << " | " << r.collisions << " | " << r.collisions_unseen << " | "
       << r.collisions_by_direction[0] << " | " << r.collisions_by_direction[1] << " | "
       << r.collisions_by_direction[2] << " | " << r.collisions_by_direction[3] << " | "
       << (hit.empty() ? "-" : hit) << " |\n";
  }
  return md.str();
}

std::string json_of(const std::vector<Row>& rows) {
  JsonObject all;
  for (const Row& r : rows) {
    JsonObject j;
    j.add("episodes", r.episodes)
        .add("timeouts", r.timeouts)
        .add("collisions", r.collisions)
        .add("out_of_bounds", r.out_of_bounds)
        .add("timeout_rate", r.rate(r.timeouts))
        .add("timeout_rate_ci95_low", wilson(r.timeouts, r.episodes).first)
        .add("timeout_rate_ci95_high", wilson(r.timeouts, r.episodes).second)
        .add("thesis_timeout_rate", r.thesis_timeout_rate)
        .add("goal_reached_rate", r.rate(r.goal_reached))
        .add("goal_reached_rate_ci95_low", wilson(r.goal_reached, r.episodes).first)
        .add("goal_reached_rate_ci95_high", wilson(r.goal_reached, r.episodes).second)
        .add("collision_rate", r.rate(r.collisions))
        .add("collisions_out_of_view", r.collisions_unseen)
        .add("collisions_ahead", r.collisions_by_direction[0])
        .add("collisions_beside", r.collisions_by_direction[1])
        .add("collisions_behind", r.collisions_by_direction[2])
        .add("collisions_above_or_below", r.collisions_by_direction[3])
        .add("collisions_by_surface", surface_counts(r))
        .add("obstacles", r.obstacles)
        .add("mean_path_length_m", r.mean_path_length_m)
        .add("mean_time_to_goal_s", r.mean_time_to_goal_s)  // null when none reached it
        .add("straight_goal_reached_rate", r.straight_goal_rate)
        .add("ceres_planner_goal_reached_rate", r.planner_goal_rate)  // null when not run
        .add("ceres_planner_ms_per_step", r.planner_ms_per_step)
        .add("act_ms_per_step", r.act_ms_per_step)
        .add("shortest_path_m", r.shortest_path_m);  // null for levelN and unprovable layouts
    all.add(r.layout, std::move(j));
  }
  return all.text();
}

// The shortest path of the collision body from the nominal spawn to the goal of a fixed layout
// (levels draw a new world per episode: NaN).
double shortest_path_of(const SimConfig& sim) {
  const EnvParams params = make_env_params(sim);
  if (!params.fixed_layout) return std::nan("");
  const sim::SolvabilityReport r = sim::check_solvable(params.layout, params.quad.body);
  if (!r.solvable) {
    std::cerr << "eval: warning: layout '" << params.layout.name
              << "' is not provably solvable: " << r.reason << "\n";
    return std::nan("");
  }
  return r.shortest_path_m;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("eval: cannot write '" + path.string() + "'");
}

void draw(const fs::path& path, const SimConfig& sim, const std::vector<EpisodeResult>& results) {
  const EnvParams params = make_env_params(sim);
  sim::WorldLayout w = params.layout;
  if (!params.fixed_layout) {
    std::mt19937_64 rng(1);
    w = sim::generate_level(params.level, rng, params.curriculum);
  }
  std::vector<TopdownTrajectory> t;
  for (const EpisodeResult& r : results) t.push_back({r.trajectory_W, r.outcome});
  plot::write_png(path.string(), draw_topdown(w, 40.0, t));
}

int run_compare(const Config& cfg, const EvalOptions& o, int workers) {
  const fs::path dir(o.out_dir);
  fs::create_directories(dir / "tmp");
  std::string studies;
  for (const std::string& s : o.studies) studies += (studies.empty() ? "" : ", ") + s;
  std::ostringstream md;
  md << "# navrl eval --compare\n\nA = `" << o.compare[0] << "`, B = `" << o.compare[1]
     << "`; studies " << studies << ", " << o.episodes << " episodes per layout, seed " << o.seed
     << " (the same episodes for both). Intervals: 95 % Wilson for each rate, normal "
        "approximation for the difference.\n\n"
     << "| study | layout | rate | A | B | B - A |\n|---|---|---|---:|---:|---:|\n";
  std::ofstream csv(dir / "compare.csv");
  csv << "study,layout,rate,a,a_lo,a_hi,b,b_lo,b_hi,diff,diff_lo,diff_hi\n";
  for (const std::string& study : o.studies) {
    for (const std::string& layout : o.layouts) {
      std::vector<Row> rows;
      for (const std::string& ck : o.compare) {
        const Loaded l = load(o, cfg, ck);
        const SimConfig sim = study_sim(l.sim, study, layout, o.jitter);
        rows.push_back(
            summarize(layout, sim, evaluate(o, ck, study, layout, dir / "tmp", workers)));
      }
      for (const auto& [name, pick] : std::vector<std::pair<std::string, int Row::*>>{
               {"timeout", &Row::timeouts},
               {"goal reached", &Row::goal_reached},
               {"collision", &Row::collisions},
               {"out of bounds", &Row::out_of_bounds}}) {
        const Row &a = rows[0], &b = rows[1];
        const double pa = a.rate(a.*pick), pb = b.rate(b.*pick);
        const auto ca = wilson(a.*pick, a.episodes), cb = wilson(b.*pick, b.episodes);
        const double se = std::sqrt(pa * (1 - pa) / std::max(1, a.episodes) +
                                    pb * (1 - pb) / std::max(1, b.episodes));
        auto pct = [](double v) {
          std::ostringstream os;
          os << std::fixed << std::setprecision(1) << 100 * v;
          return os.str();
        };
        md << "| " << study << " | " << layout << " | " << name << " | " << pct(pa) << " ["
           << pct(ca.first) << ", " << pct(ca.second) << "] | " << pct(pb) << " [" << pct(cb.first)
           << ", " << pct(cb.second) << "] | " << pct(pb - pa) << " ± " << pct(1.96 * se) << " |\n";
        csv << study << ',' << layout << ',' << name << ',' << pa << ',' << ca.first << ','
            << ca.second << ',' << pb << ',' << cb.first << ',' << cb.second << ',' << pb - pa
            << ',' << pb - pa - 1.96 * se << ',' << pb - pa + 1.96 * se << '\n';
      }
    }
  }
  write_text(dir / "compare.md", md.str());
  fs::remove_all(dir / "tmp");
  std::cout << "eval: comparison in " << (dir / "compare.md").string() << " and compare.csv\n";
  return 0;
}

// One episode as rows of (depth, VAE reconstruction, top-down with the path so far).
int run_replay(const Config& cfg, const EvalOptions& o) {
  const auto colon = o.replay.rfind(':');
  if (colon == std::string::npos)
    throw std::runtime_error("eval --replay: expected LAYOUT:EPISODE");
  const std::string layout = o.replay.substr(0, colon);
  const int index = std::stoi(o.replay.substr(colon + 1));
  const Loaded l = load(o, cfg, o.checkpoint);
  if (scripted(o)) throw std::runtime_error("eval --replay needs a --checkpoint (for the VAE)");
  const SimConfig sim = study_sim(l.sim, o.studies.front(), layout, o.jitter);
  auto ctl = controller(o, cfg, l, sim);
  const EnvParams params = make_env_params(sim);
  static const sim::EmbreeDevice device;
  Env env(params, device);
  env.reset(mix_seed(layout_seed(o.seed, layout), 0xE7A1, static_cast<std::uint64_t>(index)));
  nets::VaeReconstruction vae(l.policy.vae_model, sim.camera_height, sim.camera_width);
  const int w = sim.camera_width, h = sim.camera_height;
  std::vector<float> recon(static_cast<std::size_t>(w) * h);
  std::vector<std::vector<cv::Mat>> rows;
  std::vector<std::string> labels;
  const int every = std::max(1, params.layout.max_steps / 12);
  auto snapshot = [&](int step) {
    vae.reconstruct(env.depth().data(), 1, recon.data());
    cv::Mat top = draw_topdown(env.layout(), 12.0, {{env.trajectory(), sim::Outcome::kNone}});
    const cv::Mat d = plot::colorize_depth(env.depth().data(), w, h);
    cv::Mat scaled;
    cv::resize(top, scaled, cv::Size(), static_cast<double>(d.rows) / top.rows,
               static_cast<double>(d.rows) / top.rows);
    rows.push_back({d, plot::colorize_depth(recon.data(), w, h), scaled});
    std::ostringstream lab;
    lab << "t=" << std::fixed << std::setprecision(1) << step * params.physics.step_s() << "s";
    labels.push_back(lab.str());
  };
  snapshot(0);
  float action[3];
  std::string outcome = "running";
  for (int step = 1;; ++step) {
    ctl->act(env.state_obs().data(), env.depth().data(), 1, action);
    const StepInfo& info = env.step(action);
    const bool end = info.end.outcome != sim::Outcome::kNone;
    if (step % every == 0 || end) snapshot(step);
    if (end) {
      outcome = info.end.outcome == sim::Outcome::kTimeout     ? "timeout"
                : info.end.outcome == sim::Outcome::kCollision ? "collision"
                                                               : "out of bounds";
      break;
    }
  }
  const fs::path path = fs::path(o.out_dir) / ("replay_" + file_name(layout, {layout}) + "_" +
                                               std::to_string(index) + ".png");
  plot::write_png(path.string(), plot::grid(rows, labels));
  std::cout << "eval: episode " << index << " on " << layout << " ended by " << outcome
            << "; strip (depth | VAE reconstruction | top-down) in " << path.string() << "\n";
  return 0;
}

int run_eval(const Config& cfg, EvalOptions o) {
  o = normalised(o);
  const int workers = o.workers > 0
                          ? o.workers
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  // Workers load this process' effective configuration, so --config and --set reach them.
  fs::create_directories(fs::path(o.out_dir) / "tmp");
  o.config_file = (fs::path(o.out_dir) / "tmp" / "config.yaml").string();
  save_config(cfg, o.config_file);
  if (!o.replay.empty()) return run_replay(cfg, o);
  if (!o.compare.empty()) return run_compare(cfg, o, workers);
  const Loaded l = load(o, cfg, o.checkpoint);
  const fs::path dir(o.out_dir);
  fs::create_directories(dir / "tmp");
  std::ostringstream report;
  report << "# navrl evaluation report\n\n"
         << "- policy: " << (scripted(o) ? controller_label(o.planner) : "`" + o.checkpoint + "`");
  if (!scripted(o)) {
    const auto bytes = read_file(o.checkpoint);
    report << " (sha256 " << to_hex(sha256(bytes.data(), bytes.size())).substr(0, 16) << "…, run '"
           << l.policy.config.run.run_id << "', preset " << l.policy.config.run.preset << ")";
  }
  report << "\n- " << o.episodes << " episodes per layout, deterministic policy (mean action, "
         << "mu latent"
         << (flies_symmetric(o, l)
                 ? "; symmetrised: the mean of the policy on the observation and, mirrored back, "
                   "on its mirror image"
                 : "")
         << "), seed " << o.seed << ", spawn/goal jitter ±" << o.jitter << " m\n"
         << "- studies: nominal; mirrored = the nominal episodes reflected y -> -y "
            "(sim.mirror_world: the same task, so a gap to nominal is a side bias); state_noise = "
            "multiplicative N(1, 0.2) on states and actions "
            "(thesis §7.2.2); depth_noise = additive N(0, 0.05) on depth plus the state noise "
            "(§7.2.3); sensor_noise = the stereo camera model of sim/depth_sensor.h (sim.stereo_*: "
            "range error, quantisation, occlusion shadows, dropout, holes, speckle) plus the "
            "state noise\n"
         << "- beside every row: the baselines' goal-reached rates on the same (nominal) "
            "episodes (straight: the scripted straight-to-goal flight; ceres: the receding-horizon "
            "planner of actors/ceres_planner.h, with its compute time per step), and the shortest "
            "collision-free path of the collision "
            "body from the layout's spawn to its goal (`navrl check-layout`): what a policy "
            "gains over flying straight is the navigation\n"
         << "- command: `navrl eval"
         << (scripted(o) ? " --planner " + o.planner : " --checkpoint " + o.checkpoint)
         << (o.symmetric      ? " --symmetric"
             : o.no_symmetric ? " --no-symmetric"
                              : "")
         << " --episodes " << o.episodes << " --seed " << o.seed << "`\n\n";
  // The baselines, once per layout on the nominal study's episodes (a row's own planner is
  // its own baseline on the nominal study).
  std::map<std::pair<std::string, std::string>, Row> baseline_rows;
  auto baseline = [&](const std::string& planner, const std::string& layout) -> const Row* {
    const bool wanted = o.baseline && std::find(o.baselines.begin(), o.baselines.end(), planner) !=
                                          o.baselines.end();
    if (!wanted && planner != o.planner) return nullptr;
    const auto key = std::make_pair(planner, layout);
    if (!baseline_rows.count(key)) {
      if (!wanted) return nullptr;
      EvalOptions so = o;
      so.planner = planner;
      const std::string ck = scripted(o) ? std::string() : o.checkpoint;
      const SimConfig sim = study_sim(l.sim, "nominal", layout, o.jitter);
      baseline_rows[key] =
          summarize(layout, sim, evaluate(so, ck, "nominal", layout, dir / "tmp", workers));
    }
    return &baseline_rows[key];
  };
  std::string first_json;
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t total = o.studies.size() * o.layouts.size();
  std::size_t done = 0;
  for (const std::string& study : o.studies) {
    std::vector<Row> rows;
    fs::create_directories(dir / study);
    report << "## " << study << "\n\n";
    for (const std::string& layout : o.layouts) {
      const SimConfig sim = study_sim(l.sim, study, layout, o.jitter);
      const auto results = evaluate(o, o.checkpoint, study, layout, dir / "tmp", workers);
      rows.push_back(summarize(layout, sim, results));
      rows.back().thesis_timeout_rate = thesis_timeout_rate(study, layout);
      if (scripted(o) && study == "nominal") baseline_rows[{o.planner, layout}] = rows.back();
      if (const Row* b = baseline("straight", layout)) {
        rows.back().straight_goal_rate = b->rate(b->goal_reached);
      }
      if (const Row* b = baseline("ceres", layout)) {
        rows.back().planner_goal_rate = b->rate(b->goal_reached);
        rows.back().planner_ms_per_step = b->act_ms_per_step;
      }
      rows.back().shortest_path_m = shortest_path_of(sim);
      draw(dir / study / (file_name(layout, o.layouts) + "_topdown.png"), sim, results);
      ++done;
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const Row& r = rows.back();
      std::cerr << "eval: " << study << "/" << layout << ": " << r.episodes << " episodes, timeout "
                << std::fixed << std::setprecision(1) << 100 * r.rate(r.timeouts) << "%, goal "
                << 100 * r.rate(r.goal_reached) << "%, collision " << 100 * r.rate(r.collisions)
                << "% (" << done << "/" << total << ", " << std::setprecision(0)
                << done * o.episodes / std::max(s, 1e-9) << " episodes/s, ETA "
                << format_duration(s / done * (total - done)) << ")\n";
    }
    const std::string md = markdown_table(rows);
    write_text(dir / study / "table.md", md);
    write_csv(dir / study / "table.csv", rows);
    const std::string js = json_of(rows);
    write_text(dir / study / "results.json", js);
    if (first_json.empty()) first_json = js;
    report << md << "\n";
    const std::string collisions = collision_table(rows);
    write_text(dir / study / "collisions.md", collisions);
    report << "What the collisions hit: \"outside the camera's view\" is a contact with no seen "
              "point within sim.collision_margin_m of the body; the bearing is that of the surface "
              "nearest to the body's centre, about z_B from x_B (EpisodeResult in "
              "actors/evaluator.h).\n\n"
           << collisions << "\n";
    for (const std::string& layout : o.layouts) {
      report << "![" << study << " " << layout << "](" << study << "/"
             << file_name(layout, o.layouts) << "_topdown.png)\n";
    }
    report << "\nTrajectories: green timeout, red collision, blue out of bounds.\n\n";
  }
  if (!scripted(o)) {
    report << "## Configuration of the checkpoint's run\n\n```yaml\n"
           << to_yaml(l.policy.config) << "```\n";
  }
  write_text(dir / "report.md", report.str());
  if (!o.json.empty()) write_text(o.json, first_json);
  fs::remove_all(dir / "tmp");
  std::cout << "eval: report in " << (dir / "report.md").string() << " (tables, CSV, JSON and "
            << "top-down PNGs per study in " << dir.string() << ")\n";
  return 0;
}

void add_eval_options(CLI::App& cmd, EvalOptions& o) {
  cmd.add_option("--checkpoint", o.checkpoint,
                 "a learner checkpoint (RUN/checkpoints/latest.ckpt)");
  cmd.add_flag("--straight", o.straight, "fly the scripted straight-to-goal policy instead");
  cmd.add_option("--planner", o.planner,
                 "fly a planner instead of a checkpoint's policy: straight (scripted "
                 "straight-to-goal) or ceres (receding-horizon planner, planner.* config)")
      ->check(CLI::IsMember({"straight", "ceres"}));
  cmd.add_option("--seed", o.seed, "root seed of the episodes")->check(CLI::Range(0.0, 9e15));
  cmd.add_option("--jitter", o.jitter, "spawn/goal jitter per episode [m]")
      ->check(CLI::Range(0.0, 10.0));
  cmd.add_option("--obstacle-height", o.obstacle_height,
                 "override sim.obstacle_height of the evaluated worlds (the run's or the "
                 "checkpoint's): auto, asset or ceiling")
      ->check(CLI::IsMember({"auto", "asset", "ceiling"}));
  cmd.add_option("--obstacle-cap", o.obstacle_cap_m,
                 "sim.obstacle_cap_m of the evaluated worlds, whatever the run trained with "
                 "(default: --set sim.obstacle_cap_m, else 0: obstacles end at the height "
                 "bound); every episode has the cap [m]")
      ->check(CLI::Range(0.0, 10.0));
  cmd.add_flag("--symmetric", o.symmetric,
               "fly the policy symmetrised (policy.symmetric): the mean of its action on the "
               "observation and, mirrored back, on the observation's mirror image, so a mirrored "
               "world is flown as the mirrored flight (twice the encoder and policy work)");
  cmd.add_flag("--no-symmetric", o.no_symmetric,
               "fly the policy itself, whatever its run's policy.symmetric says");
  cmd.add_option("--batch", o.batch, "envs per worker stepped together")
      ->check(CLI::Range(1, 1024));
}

}  // namespace

void register_eval_command(cli::CommandRegistry& registry) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App& cmd =
      registry.add(nullptr, "eval", "evaluate a checkpoint on the evaluation layouts (thesis §7.2)",
                   [o](const Config& cfg) { return run_eval(cfg, *o); });
  add_eval_options(cmd, *o);
  cmd.add_option("--layouts", o->layouts,
                 "layouts: easy, medium, hard, hard-swapped, large, levelN or a YAML file")
      ->delimiter(',');
  cmd.add_option("--studies", o->studies,
                 "nominal, mirrored, state_noise, depth_noise, sensor_noise")
      ->delimiter(',');
  cmd.add_option("--episodes", o->episodes, "episodes per layout")->check(CLI::Range(1, 10000000));
  cmd.add_option("--workers", o->workers, "worker processes (0: one per core)")
      ->check(CLI::Range(0, 1024));
  cmd.add_option("--output-dir,-o", o->out_dir, "where the report goes");
  cmd.add_option("--json", o->json, "also write the first study's results as JSON here");
  cmd.add_option("--compare", o->compare, "two checkpoints on the same layouts and seeds")
      ->expected(2);
  cmd.add_option("--replay", o->replay, "LAYOUT:EPISODE: one episode as a picture strip");
  cmd.add_flag("--no-baseline{false}", o->baseline, "skip the baseline runs beside each layout");
  cmd.add_option("--baselines", o->baselines,
                 "planners run beside each layout on the nominal episodes: straight, ceres "
                 "(default straight)")
      ->delimiter(',');

  auto w = std::make_shared<WorkerOptions>();
  CLI::App& worker = registry.add(
      nullptr, "eval-worker", "one worker of 'navrl eval' (internal)",
      [w](const Config& cfg) { return run_worker(cfg, *w); },
      /*print_config=*/false);
  worker.group("");  // hidden: started by `navrl eval`
  add_eval_options(worker, w->eval);
  worker.add_option("--layout", w->layout)->required();
  worker.add_option("--study", w->study)->required();
  worker.add_option("--first", w->first)->required();
  worker.add_option("--count", w->count)->required();
  worker.add_option("--out", w->out)->required();
}

}  // namespace navrl::actors
