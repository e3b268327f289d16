// `navrl bench e2e`: the training system's speed on this machine, end to end. It runs
// `navrl train` (a learner and N actor processes) for a fixed number of iterations and
// reports the accepted env steps per second after a warm-up, per core used, the learner's
// share of the wall time, and where an env step's time goes: the actors' stages
// (actors/actor_timing.h, written by each actor at exit) and the learner's update.
#include "learner/bench_e2e.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "actors/actor_timing.h"
#include "cli/app.h"
#include "config/config_io.h"
#include "learner/learner.h"
#include "learner/train_command.h"
#include "learner/vae_trainer.h"
#include "nets/encoder_inference.h"
#include "util/json.h"
#include "util/sections.h"
#include "util/stop.h"
#include "util/subprocess.h"

namespace navrl::learner {
namespace {

namespace fs = std::filesystem;

struct E2eOptions {
  int actors = -1;  // -1: navrl train's default (one per core)
  int iterations = 12;
  int warmup = 2;
  int level = 5;
  double max_minutes = 30;
  std::string run_dir;  // "" = a temporary directory, removed afterwards
  std::string json;
};

// The columns of metrics.csv by name, every row (an empty cell reads NaN).
std::map<std::string, std::vector<double>> read_metrics(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("bench e2e: no metrics in " + path);
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) names.push_back(c);
  std::map<std::string, std::vector<double>> columns;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string cell;
    for (const std::string& name : names) {
      if (!std::getline(ls, cell, ',')) cell.clear();
      columns[name].push_back(cell.empty() ? std::nan("") : std::stod(cell));
    }
  }
  return columns;
}

std::size_t metrics_rows(const std::string& path) {
  std::ifstream in(path);
  std::size_t lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  return lines > 0 ? lines - 1 : 0;
}

// The stage times of the run's actors, summed (actors/actor_timing.h). An actor killed
// before it wrote any (navrl train ends one that does not stop within 10 s) is left out.
struct ActorTotals {
  int actors = 0;
  double env_steps = 0, loop_s = 0;
  std::map<std::string, double> stage_s;
};

ActorTotals read_actor_timing(const std::string& run_dir, int actors) {
  ActorTotals t;
  for (int i = 0; i < actors; ++i) {
    const std::string path = actor_timing_path(run_dir, static_cast<std::size_t>(i));
    const auto steps = read_json_number(path, {"env_steps"});
    const auto loop = read_json_number(path, {"loop_s"});
    if (!steps || !loop || *steps <= 0) {
      std::cerr << "bench e2e: actor " << i << " wrote no stage times (" << path
                << "); its stages are left out\n";
      continue;
    }
    ++t.actors;
    t.env_steps += *steps;
    t.loop_s += *loop;
    for (const actors::TimingStage& stage : actors::kTimingStages) {
      t.stage_s[stage.key] += read_json_number(path, {std::string(stage.key) + "_s"}).value_or(0);
    }
  }
  return t;
}

// The last `n` lines of the file at `path`, for a failed run.
std::string tail(const std::string& path, int n) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::string out;
  for (std::size_t i = lines.size() > static_cast<std::size_t>(n) ? lines.size() - n : 0;
       i < lines.size(); ++i) {
    out += "    " + lines[i] + "\n";
  }
  return out;
}

std::string make_temp_dir() {
  std::string pattern = (fs::temp_directory_path() / "navrl-bench-e2e.XXXXXX").string();
  if (!mkdtemp(pattern.data())) throw std::runtime_error("bench e2e: cannot create a temp dir");
  return pattern;
}

int run_bench_e2e(Config cfg, const E2eOptions& o) {
  if (o.warmup >= o.iterations) {
    throw config::ConfigError("bench e2e: --warmup " + std::to_string(o.warmup) +
                              " leaves nothing to measure of --iterations " +
                              std::to_string(o.iterations) + " (need warmup < iterations)");
  }
  const bool keep = !o.run_dir.empty();
  const std::string dir = keep ? o.run_dir : make_temp_dir();
  if (keep && fs::exists(fs::path(dir) / "metrics.csv")) {
    throw config::ConfigError("bench e2e: --run-dir " + dir +
                              " already holds a run (metrics.csv); give a new directory");
  }
  fs::create_directories(dir);

  // A run of its own (topics named by the run id never mix with another run's) at a fixed
  // curriculum level: no promotion, no demotion, so every iteration flies the same worlds.
  cfg.run.run_id = "bench-e2e-" + std::to_string(getpid());
  cfg.run.run_dir = dir;
  if (o.actors > 0) cfg.train.actors = o.actors;
  cfg.train.max_iterations = o.iterations;
  cfg.train.max_minutes = o.max_minutes;
  cfg.train.until_level = -1;
  cfg.train.until_success = 0;
  cfg.sim.level = o.level;
  cfg.learner.max_level = o.level;
  cfg.learner.demote_threshold = 0;
  cfg.learner.validate_every = 0;  // a validation child would share the timed cores
  const TrainCores placement = train_cores(cfg);
  const int n_actors = static_cast<int>(placement.actors.size());
  std::set<int> cores(placement.actors.begin(), placement.actors.end());
  cores.insert(placement.learner);

  // Without a trained VAE for the image size (thesis), an untrained one: an encoder costs
  // the same whatever its weights, and navrl train's pretraining stage would take minutes.
  if (cfg.learner.vae.empty() && cfg.learner.init_from.empty() && reference_vae_path(cfg).empty()) {
    const std::string vae = (fs::path(dir) / "untrained_vae.blob").string();
    VaeTrainer untrained(cfg.sim.camera_height, cfg.sim.camera_width, cfg.vae,
                         static_cast<std::uint64_t>(cfg.run.seed), cfg.sim.camera_max_range_m);
    write_file_atomic(vae, untrained.model_blob());
    cfg.learner.vae = vae;
    std::cerr << "bench e2e: no trained VAE for " << cfg.sim.camera_width << "x"
              << cfg.sim.camera_height << "; using an untrained one (same cost per image)\n";
  }
  const std::string cfg_file = (fs::path(dir) / "bench_config.yaml").string();
  save_config(cfg, cfg_file);

  const std::string log = (fs::path(dir) / "train.log").string();
  const std::string metrics = (fs::path(dir) / "metrics.csv").string();
  std::cerr << "bench e2e: navrl train, " << n_actors << " actor(s) x " << cfg.actor.num_envs
            << " envs, " << cfg.sim.camera_width << "x" << cfg.sim.camera_height << ", level "
            << o.level << ", " << o.iterations << " iterations of " << cfg.ppo.steps_per_iteration
            << " steps; log " << log << "\n";
  SpawnOptions spawn;
  spawn.log_file = log;
  ChildProcess train({cli::self_executable(), "train", "--config", cfg_file}, spawn);
  std::optional<int> code;
  std::size_t reported = 0;
  auto last_report = std::chrono::steady_clock::now();
  while (!(code = train.wait(std::chrono::milliseconds(200)))) {
    if (stop_requested()) {
      train.signal(SIGINT);
      code = train.wait(std::chrono::seconds(60));
      break;
    }
    if (std::chrono::steady_clock::now() - last_report > std::chrono::seconds(10)) {
      last_report = std::chrono::steady_clock::now();
      const std::size_t rows = metrics_rows(metrics);
      if (rows != reported) {
        std::cerr << "bench e2e: iteration " << rows << "/" << o.iterations << "\n";
        reported = rows;
      }
    }
  }
  if (stop_requested()) {
    std::cerr << "bench e2e: interrupted; the run is in " << dir << "\n";
    return 1;
  }
  if (code.value_or(1) != 0) {
    std::cerr << "bench e2e: navrl train exited with " << code.value_or(-1) << "; the run is in "
              << dir << "; the end of " << log << ":\n"
              << tail(log, 20);
    return 1;
  }

  auto m = read_metrics(metrics);
  const std::size_t rows = m["iteration"].size();
  if (rows <= static_cast<std::size_t>(o.warmup)) {
    std::cerr << "bench e2e: the run stopped after " << rows << " iteration(s), within the "
              << o.warmup << " warm-up ones (train.max_minutes " << o.max_minutes
              << "); the run is in " << dir << "\n";
    return 1;
  }
  // The measured window: after iteration `warmup` (the learner's start for 0) to the last.
  const std::size_t w = static_cast<std::size_t>(o.warmup);
  const double wall0 = w > 0 ? m["wall_s"][w - 1] : 0.0;
  const double steps0 = w > 0 ? m["env_steps"][w - 1] : 0.0;
  const double wall_s = m["wall_s"].back() - wall0;
  const double steps = m["env_steps"].back() - steps0;
  double update_s = 0;
  for (std::size_t i = w; i < rows; ++i) update_s += m["update_s"][i];
  const ActorTotals a = read_actor_timing(dir, n_actors);
  if (a.actors == 0) {
    std::cerr << "bench e2e: no actor wrote its stage times; the run is in " << dir << "\n";
    return 1;
  }

  const double rate = steps / wall_s;
  const double per_core = rate / static_cast<double>(cores.size());
  const double learner_share = update_s / wall_s;
  const double actor_ms = a.env_steps > 0 ? 1e3 / a.env_steps : std::nan("");
  const double update_ms = 1e3 * update_s / steps;
  const char* precision = nets::to_string(nets::encoder_precision(cfg.actor.encoder_precision));

  std::cout << "navrl train, " << cfg.run.preset << " preset (" << cfg.sim.camera_width << "x"
            << cfg.sim.camera_height << "), " << n_actors << " actor(s) x " << cfg.actor.num_envs
            << " envs + learner on " << cores.size() << " core(s), level " << o.level << ", "
            << cfg.ppo.mode << ", " << precision << " encoder; iterations " << w + 1 << "-" << rows
            << " of " << rows << " (" << o.warmup << " warm-up), " << std::fixed
            << std::setprecision(1) << wall_s << " s, " << std::setprecision(0) << steps
            << " accepted env steps\n"
            << std::left << std::setw(28) << "accepted env-steps/s" << std::right << std::setw(10)
            << rate << "\n"
            << std::left << std::setw(28) << "  per core" << std::right << std::setw(10) << per_core
            << "\n"
            << std::left << std::setw(28) << "learner update share" << std::right
            << std::setprecision(1) << std::setw(9) << 100 * learner_share << "%\n"
            << "per env step [ms]: the actors' loop by stage (all their running time), "
            << "then the learner's update\n";
  JsonObject js;
  js.add("preset", cfg.run.preset);
  js.add("actors", n_actors);
  js.add("encoder_precision", precision);
  js.add("envs_per_actor", cfg.actor.num_envs);
  js.add("cores", static_cast<int>(cores.size()));
  js.add("iterations_measured", static_cast<int>(rows - w));
  js.add("env_steps_per_s", rate);
  js.add("env_steps_per_s_per_core", per_core);
  js.add("learner_share", learner_share);
  for (const actors::TimingStage& stage : actors::kTimingStages) {
    const double ms = a.stage_s.at(stage.key) * actor_ms;
    std::cout << "  " << std::left << std::setw(26) << stage.key << std::right
              << std::setprecision(3) << std::setw(10) << ms << std::setprecision(1) << std::setw(7)
              << 100 * a.stage_s.at(stage.key) / a.loop_s << "%  " << stage.what << "\n";
    js.add(std::string(stage.key) + "_ms_per_step", ms);
  }
  std::cout << "  " << std::left << std::setw(26) << "actor loop" << std::right
            << std::setprecision(3) << std::setw(10) << a.loop_s * actor_ms << "   = "
            << std::setprecision(0) << a.env_steps / a.loop_s * a.actors
            << " env-steps/s over the actors (accepted or not)\n"
            << "  " << std::left << std::setw(26) << "learner_update" << std::right
            << std::setprecision(3) << std::setw(10) << update_ms
            << "          PPO update per accepted env step\n";
  js.add("actor_loop_ms_per_step", a.loop_s * actor_ms);
  js.add("learner_update_ms_per_step", update_ms);
  if (!o.json.empty()) {
    js.write(o.json);
    std::cerr << "bench e2e: wrote " << o.json << "\n";
  }
  if (!keep) fs::remove_all(dir);
  return 0;
}

}  // namespace

void register_bench_e2e(cli::CommandRegistry& registry) {
  CLI::App& bench = registry.group("bench", "benchmarks that print a table (and --json)");
  auto o = std::make_shared<E2eOptions>();
  CLI::App& e2e = registry.add(
      &bench, "e2e",
      "navrl train end to end: accepted env-steps/s, per core, learner share, ms per stage",
      [o](const Config& cfg) { return run_bench_e2e(cfg, *o); });
  e2e.add_option("--actors", o->actors,
                 "actor processes (default: navrl train's, one per core; the learner shares "
                 "the first core up to 4 cores)")
      ->check(CLI::Range(1, 1024));
  e2e.add_option("--iterations", o->iterations, "PPO iterations to run, warm-up included")
      ->check(CLI::Range(1, 100000));
  e2e.add_option("--warmup", o->warmup, "first iterations left out of the rates")
      ->check(CLI::Range(0, 100000));
  e2e.add_option("--level", o->level, "curriculum level the run stays at")->check(CLI::Range(0, 7));
  e2e.add_option("--max-minutes", o->max_minutes, "give up after this long (train.max_minutes)")
      ->check(CLI::Range(0.1, 1e6));
  e2e.add_option("--run-dir", o->run_dir,
                 "keep the run here (default: a temporary directory, removed afterwards)");
  e2e.add_option("--json", o->json, "also write a flat JSON object");
  e2e.footer(
      "Defaults: 12 iterations, 2 of them warm-up. The fast preset takes about a minute on 2 "
      "cores; thesis (480x270, 4096 steps per iteration, an untrained VAE when none is "
      "committed) several minutes.");
}

}  // namespace navrl::learner
