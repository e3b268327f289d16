// `navrl check-layout`: the solvability search of sim/solvability.h on fixed layouts and on
// the worlds the curriculum generator hands out, as a table and a JSON object keyed by
// layout name. Exit code 1 if any world is unsolvable.
#include "actors/check_layout_command.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "actors/env.h"
#include "actors/env_pool.h"
#include "cli/app.h"
#include "sim/solvability.h"
#include "util/json.h"
#include "util/paths.h"
#include "util/stop.h"

namespace navrl::actors {
namespace {

namespace fs = std::filesystem;

struct CheckOptions {
  std::vector<std::string> layouts;  // empty: every shipped layout in sim.envs_dir
  int worlds = 10;                   // generated worlds per levelN entry, each fine-checked
  int draws = 1000;                  // raw draws per levelN entry through the reset check
  double resolution_m = 0.1;
  std::string json;
};

// A table cell: fixed digits, "null" when not measured.
std::string fixed(double v, int digits = 3) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

// "levelN" with N in 0-7, else -1.
int level_of(const std::string& name) {
  if (name.size() == 6 && name.rfind("level", 0) == 0 && std::isdigit(name[5])) {
    const int level = name[5] - '0';
    if (level < sim::kNumLevels) return level;
  }
  return -1;
}

std::vector<std::string> shipped_layouts(const std::string& envs_dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(find_project_path(envs_dir), ec)) {
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  }
  if (ec || names.empty()) {
    throw std::runtime_error("check-layout: no layouts in '" + envs_dir + "'");
  }
  std::sort(names.begin(), names.end());
  return names;
}

struct Entry {
  std::string name;
  int obstacles = 0;
  std::string obstacle_height;
  sim::SolvabilityReport report;
  // Curriculum worlds only.
  int level = -1;
  std::uint64_t seed = 0;
  int regenerations = 0;
};

JsonObject entry_json(const Entry& e, double resolution_m) {
  JsonObject j;
  j.add("solvable", e.report.solvable)
      .add("shortest_path_m", e.report.solvable ? e.report.shortest_path_m : std::nan(""))
      .add("straight_line_blocked", e.report.straight_line_blocked)
      .add("reason", e.report.reason)
      .add("obstacles", e.obstacles)
      .add("obstacle_height", e.obstacle_height)
      .add("resolution_m", resolution_m)
      .add("grid_ms", e.report.grid_ms)
      .add("search_ms", e.report.search_ms);
  if (e.level >= 0) {
    j.add("seed", std::to_string(e.seed)).add("regenerations", e.regenerations);
  }
  return j;
}

void print_row(const Entry& e) {
  std::cout << std::left << std::setw(22) << e.name << std::right << std::setw(5) << e.obstacles
            << std::setw(9) << e.obstacle_height << std::setw(10)
            << (e.report.solvable ? "yes" : "NO") << std::setw(11)
            << (e.report.solvable ? fixed(e.report.shortest_path_m, 2) : "-") << std::setw(10)
            << (e.report.straight_line_blocked ? "blocked" : "free") << std::setw(10)
            << fixed(e.report.grid_ms + e.report.search_ms, 0);
  if (!e.report.solvable) std::cout << "   " << e.report.reason;
  std::cout << "\n";
}

int run_check_layout(const Config& cfg, const CheckOptions& o) {
  const std::vector<std::string> names =
      o.layouts.empty() ? shipped_layouts(cfg.sim.envs_dir) : o.layouts;
  sim::SolvabilityParams check;
  check.resolution_m = o.resolution_m;
  std::cout << "collision body " << cfg.sim.body_length_m << " x " << cfg.sim.body_width_m << " x "
            << cfg.sim.body_height_m << " m, grid " << o.resolution_m
            << " m; sim.obstacle_height=" << cfg.sim.obstacle_height << "\n"
            << std::left << std::setw(22) << "layout" << std::right << std::setw(5) << "obst"
            << std::setw(9) << "height" << std::setw(10) << "solvable" << std::setw(11)
            << "path [m]" << std::setw(10) << "straight" << std::setw(10) << "ms"
            << "\n";
  bool all_solvable = true;
  JsonObject js;
  for (const std::string& name : names) {
    if (stop_requested()) throw std::runtime_error("check-layout: interrupted");
    SimConfig sim = cfg.sim;
    const int level = level_of(name);
    if (level >= 0) {
      sim.layout.clear();
      sim.level = level;
    } else {
      sim.layout = name;
    }
    const EnvParams params = make_env_params(sim);
    const sim::CollisionBody& body = params.quad.body;
    if (level < 0) {
      Entry e;
      e.name = params.layout.name;
      e.obstacles = static_cast<int>(params.layout.obstacles.size());
      e.obstacle_height = sim::obstacle_height_name(params.layout.obstacle_height);
      e.report = sim::check_solvable(params.layout, body, check);
      all_solvable &= e.report.solvable;
      print_row(e);
      js.add(name, entry_json(e, o.resolution_m));
      continue;
    }
    // The worlds the curriculum generator hands out (Env::reset's own check at
    // sim.world_check_resolution_m), each proven again by the fine search here; then raw
    // draws through the reset check alone, to count how often the generator has to redraw and
    // how many of those redraws the fine search also finds unsolvable.
    sim::SolvabilityParams reset_check;
    reset_check.resolution_m = cfg.sim.world_check_resolution_m;
    int solvable = 0, regenerations = 0, blocked = 0;
    double path_sum = 0, reset_ms = 0;
    std::vector<JsonObject> worlds;
    for (int k = 0; k < o.worlds; ++k) {
      Entry e;
      e.level = level;
      e.seed =
          mix_seed(static_cast<std::uint64_t>(cfg.run.seed), 0xC4EC, static_cast<std::uint64_t>(k));
      e.name = name + "/" + std::to_string(k);
      std::mt19937_64 rng(e.seed);
      sim::WorldLayout w;
      if (reset_check.resolution_m > 0) {
        const auto t0 = std::chrono::steady_clock::now();
        sim::GeneratedWorld g =
            sim::generate_solvable_level(level, rng, params.curriculum, body, reset_check);
        reset_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                        .count();
        w = std::move(g.layout);
        e.regenerations = g.regenerations;
      } else {
        w = sim::generate_level(level, rng, params.curriculum);
      }
      e.obstacles = static_cast<int>(w.obstacles.size());
      e.obstacle_height = sim::obstacle_height_name(w.obstacle_height);
      e.report = sim::check_solvable(w, body, check);
      print_row(e);
      solvable += e.report.solvable;
      regenerations += e.regenerations;
      blocked += e.report.straight_line_blocked;
      if (e.report.solvable) path_sum += e.report.shortest_path_m;
      worlds.push_back(entry_json(e, o.resolution_m));
    }
    all_solvable &= solvable == o.worlds;
    int rejected = 0, rejected_unsolvable = 0;
    double draw_ms = 0;
    if (reset_check.resolution_m > 0) {
      for (int k = 0; k < o.draws && !stop_requested(); ++k) {
        std::mt19937_64 rng(mix_seed(static_cast<std::uint64_t>(cfg.run.seed), 0xD4A3,
                                     static_cast<std::uint64_t>(k)));
        const sim::WorldLayout w = sim::generate_level(level, rng, params.curriculum);
        const auto t0 = std::chrono::steady_clock::now();
        const bool pass = sim::quick_solvable(w, body, reset_check);
        draw_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                       .count();
        if (!pass) {
          ++rejected;
          rejected_unsolvable += !sim::check_solvable(w, body, check).solvable;
        }
      }
    }
    const int draws = o.worlds + regenerations;
    std::cout << name << ": " << solvable << "/" << o.worlds << " generated worlds solvable ("
              << regenerations << " regenerations while drawing them, "
              << fixed(reset_ms / std::max(1, o.worlds), 1)
              << " ms per world handed out); the reset check rejects " << rejected << " of "
              << o.draws << " raw draws (" << fixed(draw_ms / std::max(1, o.draws), 2)
              << " ms each), of which " << rejected_unsolvable << " are unsolvable at "
              << o.resolution_m << " m too\n";
    JsonObject level_json;
    level_json.add("solvable", solvable == o.worlds)
        .add("shortest_path_m", solvable ? path_sum / solvable : std::nan(""))
        .add("straight_line_blocked", blocked == o.worlds)
        .add("level", level)
        .add("worlds", o.worlds)
        .add("solvable_worlds", solvable)
        .add("straight_line_blocked_worlds", blocked)
        .add("draws", draws)
        .add("regenerations", regenerations)
        .add("reset_check_resolution_m", reset_check.resolution_m)
        .add("reset_check_ms_per_world", reset_ms / std::max(1, o.worlds))
        .add("raw_draws", o.draws)
        .add("rejected_draws", rejected)
        .add("rejected_draws_unsolvable", rejected_unsolvable)
        .add("reset_check_ms_per_draw", draw_ms / std::max(1, o.draws))
        .add("generated", std::move(worlds));
    js.add(name, std::move(level_json));
  }
  if (!o.json.empty()) {
    js.write(o.json);
    std::cerr << "check-layout: wrote " << o.json << "\n";
  }
  std::cout << (all_solvable ? "every world is solvable\n" : "SOME WORLDS ARE NOT SOLVABLE\n");
  return all_solvable ? 0 : 1;
}

}  // namespace

void register_check_layout_command(cli::CommandRegistry& registry) {
  auto o = std::make_shared<CheckOptions>();
  CLI::App& cmd = registry.add(
      nullptr, "check-layout",
      "prove layouts solvable: a 3-D search for the drone's collision body from spawn to goal",
      [o](const Config& cfg) { return run_check_layout(cfg, *o); });
  cmd.add_option("--layouts", o->layouts,
                 "layout names, levelN (random worlds of a level) or YAML files; default: every "
                 "layout in sim.envs_dir")
      ->delimiter(',');
  cmd.add_option("--worlds", o->worlds,
                 "generated worlds per levelN entry, each proven by the fine search")
      ->check(CLI::Range(1, 100000));
  cmd.add_option("--draws", o->draws,
                 "raw draws per levelN entry through the generator's reset check alone (how "
                 "often it regenerates)")
      ->check(CLI::Range(0, 10000000));
  cmd.add_option("--resolution", o->resolution_m,
                 "grid cell size [m]; every size gives a sound proof, coarser ones call more "
                 "narrow passages unsolvable")
      ->check(CLI::Range(0.02, 0.5));
  cmd.add_option("--json", o->json, "write the results as a JSON object keyed by layout");
  cmd.footer(
      "A layout is solvable if the search finds a path on which the collision box "
      "(sim.body_*_m), at any yaw, touches no obstacle, wall or the ground and stays below "
      "the height bound; obstacles stand at sim.obstacle_height (auto: as the layout says). "
      "shortest_path_m is the length of that path; straight_line_blocked says whether the "
      "straight spawn-goal flight would touch an obstacle. Exit code 1 if any world is "
      "unsolvable.");
}

}  // namespace navrl::actors
