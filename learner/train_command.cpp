// `navrl train` (the main job): one learner and N actor processes on this machine, pinned to
// separate cores and supervised — a crashed actor is restarted and rejoins with the current
// weights (TRANSIENT_LOCAL). The learner applies the stop criteria (train.*); everything the
// run makes goes into run.run_dir. Actors that all stop while the learner did not tell them
// to (a signal, or a STOP it did not send) end the run with the reason and a non-zero exit.
// Without a VAE (learner.vae empty and no reference in deploy/models/) a dataset +
// VAE-pretraining stage runs first.
#include "learner/train_command.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "cli/app.h"
#include "config/resume.h"
#include "learner/learner.h"
#include "learner/seeds_report.h"
#include "nets/encoder_inference.h"
#include "util/cpu_affinity.h"
#include "util/json.h"
#include "util/stop.h"
#include "util/subprocess.h"

namespace navrl::learner {
namespace {

namespace fs = std::filesystem;

// navrl train's exit code when all its actors stopped while the learner ran on.
constexpr int kExitActorsGone = 3;

struct TrainOptions {
  std::string run_dir;
  double max_minutes = -1;
  int until_level = -2;
  int actors = -1;
  bool resume = false;
  bool record = false;
  std::string init_from;
  std::vector<std::int64_t> seeds;  // several runs, one per seed, and their summary
};

std::vector<int> parse_cores(const std::string& list) {
  std::vector<int> cores;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) cores.push_back(std::stoi(item));
  return cores;
}

// Copies what a child wrote to `path` since the last call to stderr (the learner's status
// lines reach the terminal and stay in logs/learner.log).
class LogTail {
 public:
  explicit LogTail(std::string path) : path_(std::move(path)) {}
  void pump() {
    std::ifstream in(path_, std::ios::binary);
    if (!in) return;
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk((std::istreambuf_iterator<char>(in)), {});
    offset_ += chunk.size();
    std::cerr << chunk << std::flush;
  }

 private:
  std::string path_;
  std::size_t offset_ = 0;
};

// The last non-empty line of the file at `path` ("" if none).
std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

// Whether the file at `path` holds `needle` after its first `from` bytes.
bool file_contains(const std::string& path, const std::string& needle, std::uintmax_t from) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(from));
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  return text.find(needle) != std::string::npos;
}

int run_stage(const std::vector<std::string>& argv, const std::string& what) {
  std::cerr << "train: " << what << "\n";
  ChildProcess child(argv);
  std::optional<int> code;
  while (!(code = child.wait(std::chrono::milliseconds(200)))) {
    if (stop_requested()) {
      child.signal(SIGINT);
      code = child.wait(std::chrono::seconds(30));
      break;
    }
  }
  return code.value_or(1);
}

int run_train(Config cfg, const TrainOptions& o) {
  // The actors and the learner run on this machine: refuse bf16 on a CPU without it here,
  // once, rather than in every process the supervisor would restart.
  nets::encoder_precision(cfg.actor.encoder_precision);
  nets::precision_setting("vae.precision", cfg.vae.precision);
  if (!o.run_dir.empty()) cfg.run.run_dir = o.run_dir;
  if (o.max_minutes >= 0) cfg.train.max_minutes = o.max_minutes;
  if (o.until_level >= -1) cfg.train.until_level = o.until_level;
  if (o.actors >= 0) cfg.train.actors = o.actors;
  if (!o.init_from.empty()) cfg.learner.init_from = o.init_from;
  if (o.resume && !o.init_from.empty()) {
    throw std::invalid_argument(
        "navrl train: --resume and --init-from exclude each other: --resume continues the run "
        "in --run-dir (its checkpoint wins over learner.init_from), --init-from starts a new "
        "run from a policy");
  }
  const fs::path dir(cfg.run.run_dir);
  // The run goes on with the settings it was started with (config/resume.h).
  if (o.resume) cfg = resume_run_config(cfg, "train", std::cerr);
  fs::create_directories(dir / "logs");
  const std::string exe = cli::self_executable();

  // Stage 0: a VAE for the preset's image size.
  if (cfg.learner.vae.empty() && cfg.learner.init_from.empty() && reference_vae_path(cfg).empty()) {
    const fs::path vae_dir = dir / "vae";
    const fs::path model = vae_dir / "vae_model.blob";
    if (!fs::exists(model)) {
      const std::string stage_cfg = (dir / "pretrain_config.yaml").string();
      save_config(cfg, stage_cfg);
      const int workers = std::max(1, static_cast<int>(allowed_cores().size()));
      int code = run_stage({exe, "dataset", "--config", stage_cfg, "--frames",
                            std::to_string(cfg.train.pretrain_frames), "--workers",
                            std::to_string(workers), "-o", (vae_dir / "depth.h5").string()},
                           "no VAE for " + std::to_string(cfg.sim.camera_width) + "x" +
                               std::to_string(cfg.sim.camera_height) +
                               ": pretraining stage 1/2, depth dataset");
      if (code == 0) {
        code = run_stage({exe, "vae-train", "--config", stage_cfg, "--set",
                          "vae.epochs=" + std::to_string(cfg.train.pretrain_epochs), "--data",
                          (vae_dir / "depth.h5").string(), "-o", vae_dir.string()},
                         "pretraining stage 2/2, VAE training");
      }
      if (code != 0 || !fs::exists(model)) {
        std::cerr << "train: VAE pretraining failed (exit " << code << "); see above\n";
        return code ? code : 1;
      }
    }
    cfg.learner.vae = model.string();
  }

  const TrainCores placement = train_cores(cfg);
  const int learner_core = placement.learner;
  const int n_actors = static_cast<int>(placement.actors.size());
  // The recorder inside the learner must see every chunk, the first ones included.
  if (o.record) cfg.actor.wait_readers = std::max(cfg.actor.wait_readers, 2);
  const std::string cfg_file = (dir / "train_config.yaml").string();
  save_config(cfg, cfg_file);

  std::cerr << "train: learner on core " << learner_core << ", " << n_actors
            << " actor(s) on core(s)";
  for (const int core : placement.actors) std::cerr << ' ' << core;
  std::cerr << "; logs in " << (dir / "logs").string() << "\n";

  const std::string learner_log = (dir / "logs" / "learner.log").string();
  std::vector<std::string> learner_argv = {exe,      "learner", "--config",
                                           cfg_file, "--cpu",   std::to_string(learner_core)};
  if (o.resume) learner_argv.push_back("--resume");
  if (o.record) {
    // A resumed run records into a new file next to the earlier ones.
    std::string log = (dir / "experience.db3").string();
    for (int k = 1; fs::exists(log); ++k)
      log = (dir / ("experience_" + std::to_string(k) + ".db3")).string();
    learner_argv.insert(learner_argv.end(), {"--record", log});
    std::cerr << "train: recording the run to " << log << "\n";
  }
  SpawnOptions learner_spawn;
  learner_spawn.log_file = learner_log;  // appended to: a resumed run's log holds the earlier
  const std::uintmax_t learner_log_start = fs::exists(learner_log) ? fs::file_size(learner_log) : 0;
  ChildProcess learner(learner_argv, learner_spawn);
  LogTail tail(learner_log);

  struct ActorSlot {
    std::unique_ptr<ChildProcess> process;
    int restarts = 0;
    bool finished = false;  // exited cleanly (told to stop): not restarted
    int exit_code = 0;      // once finished
    int core = 0;
  };
  std::vector<ActorSlot> actors(static_cast<std::size_t>(n_actors));
  auto actor_log = [&](std::size_t i) {
    return (dir / "logs" / ("actor_" + std::to_string(i) + ".log")).string();
  };
  auto spawn_actor = [&](std::size_t i) {
    SpawnOptions s;
    s.log_file = actor_log(i);
    actors[i].process = std::make_unique<ChildProcess>(
        std::vector<std::string>{exe, "actor", "--config", cfg_file, "--id", std::to_string(i),
                                 "--cpu", std::to_string(actors[i].core), "--timing-json",
                                 actor_timing_path(dir.string(), i)},
        s);
  };
  for (std::size_t i = 0; i < actors.size(); ++i) {
    actors[i].core = placement.actors[i];
    spawn_actor(i);
  }

  // Every actor gone, and the learner never said it told them to stop: a signal or a STOP it
  // did not send ended them, and the learner would wait for experience until its budget.
  bool learner_stopping = false;  // its log says it told the actors to stop
  auto actors_stopped_on_their_own = [&] {
    const bool all_finished =
        std::all_of(actors.begin(), actors.end(), [](const ActorSlot& a) { return a.finished; });
    if (actors.empty() || !all_finished) return false;
    if (!learner_stopping) {
      learner_stopping = file_contains(learner_log, kStoppingActors, learner_log_start);
    }
    return !learner_stopping;
  };
  std::optional<int> learner_code;
  bool forwarded = false;
  bool actors_gone = false;
  while (!(learner_code = learner.wait(std::chrono::milliseconds(200)))) {
    tail.pump();
    if (stop_requested() && !forwarded) {
      learner.signal(SIGINT);  // the learner checkpoints and tells the actors to stop
      forwarded = true;
    }
    for (std::size_t i = 0; i < actors.size() && !stop_requested(); ++i) {
      if (actors[i].finished || actors[i].process->running()) continue;
      const int code = actors[i].process->wait(std::chrono::milliseconds(0)).value_or(-1);
      // Exit 0 is an actor told to stop (the learner's STOP); anything else is a crash.
      if (code == 0 || !cfg.train.restart_actors) {
        actors[i].finished = true;
        actors[i].exit_code = code;
        continue;
      }
      ++actors[i].restarts;
      std::cerr << "train: actor " << i << " exited with code " << code << "; restarting it ("
                << actors[i].restarts << " restart(s), log "
                << "logs/actor_" << i << ".log)\n";
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      spawn_actor(i);
    }
    if (!actors_gone && !forwarded && actors_stopped_on_their_own()) {
      actors_gone = true;
      std::cerr << "train: all " << actors.size()
                << " actor(s) stopped while the learner runs on (it did not tell them to):\n";
      for (std::size_t i = 0; i < actors.size(); ++i) {
        std::cerr << "train:   actor " << i << " exited with code " << actors[i].exit_code << " ("
                  << actors[i].restarts << " restart(s)); the last line of logs/actor_" << i
                  << ".log: " << last_line(actor_log(i)) << "\n";
      }
      std::cerr << "train: stopping the learner (no actor is left to train with); the run "
                   "ends with exit code "
                << kExitActorsGone << "\n";
      learner.signal(SIGINT);  // it checkpoints and exits
    }
  }
  tail.pump();
  // The learner broadcast STOP; give the actors a moment to flush, then end them.
  for (auto& a : actors) {
    if (!a.process->wait(std::chrono::seconds(10))) a.process->terminate();
  }
  std::cout << "train: finished (learner exit " << *learner_code << "); run directory "
            << dir.string() << ": metrics.csv, plots/training.png, summary.json, "
            << "checkpoints/latest.ckpt, config.yaml, logs/" << std::endl;
  if (actors_gone) {
    std::cout << "train: the run ended early because all its actors stopped (see above)"
              << std::endl;
    return *learner_code ? *learner_code : kExitActorsGone;
  }
  return *learner_code;
}

// --seeds: one run per seed in <run-dir>/seed-<S> (run id <run_id>-s<S>), then seeds.md and
// seeds.json in <run-dir>: when each level passed, over the seeds (learner/seeds_report.h).
int run_train_seeds(Config cfg, TrainOptions o) {
  const fs::path base(o.run_dir.empty() ? cfg.run.run_dir : o.run_dir);
  const std::string run_id = cfg.run.run_id;
  std::vector<fs::path> runs;
  int code = 0;
  for (const std::int64_t seed : o.seeds) {
    if (stop_requested()) break;
    Config c = cfg;
    c.run.seed = seed;
    c.run.run_id = run_id + "-s" + std::to_string(seed);
    TrainOptions one = o;
    one.seeds.clear();
    one.run_dir = (base / ("seed-" + std::to_string(seed))).string();
    std::cerr << "train: seed " << seed << " (" << runs.size() + 1 << "/" << o.seeds.size()
              << ") into " << one.run_dir << "\n";
    code = std::max(code, run_train(c, one));
    runs.push_back(one.run_dir);
  }
  const SeedsReport report = seeds_report(runs, o.seeds, cfg.learner);
  report.json.write((base / "seeds.json").string());
  std::ofstream((base / "seeds.md").string()) << report.markdown;
  std::cout << report.markdown << "train: seeds summary in " << (base / "seeds.md").string()
            << "\n";
  return code;
}

}  // namespace

TrainCores train_cores(const Config& cfg) {
  const std::vector<int> cores =
      cfg.train.cpus.empty() ? allowed_cores() : parse_cores(cfg.train.cpus);
  // The learner's update is a small share of a core at the fast preset (update_s in
  // metrics.csv), so with up to 4 cores every core runs an actor and the learner shares the
  // first one; with more, the learner gets the first core to itself. More actors than
  // cores share them round robin.
  TrainCores t;
  t.learner = cores.front();
  std::vector<int> actor_cores(cores.begin() + (cores.size() > 4 ? 1 : 0), cores.end());
  const std::size_t n =
      cfg.train.actors > 0 ? static_cast<std::size_t>(cfg.train.actors) : actor_cores.size();
  if (n > actor_cores.size()) actor_cores = cores;
  for (std::size_t i = 0; i < n; ++i) t.actors.push_back(actor_cores[i % actor_cores.size()]);
  return t;
}

std::string actor_timing_path(const std::string& run_dir, std::size_t actor) {
  return (fs::path(run_dir) / "logs" / ("actor_" + std::to_string(actor) + "_timing.json"))
      .string();
}

void register_train_command(cli::CommandRegistry& registry) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App& cmd = registry.add(
      nullptr, "train", "the main job: a learner and N actor processes on this machine, supervised",
      [o](const Config& cfg) {
        return o->seeds.empty() ? run_train(cfg, *o) : run_train_seeds(cfg, *o);
      });
  cmd.add_option("--run-dir", o->run_dir, "where the run's outputs go (run.run_dir)");
  cmd.add_option("--max-minutes", o->max_minutes, "wall-clock budget (train.max_minutes, 0: none)")
      ->check(CLI::Range(0.0, 1e7));
  cmd.add_option("--until-level", o->until_level,
                 "stop once this level passes its promotion threshold, confirmed over a second "
                 "window (train.until_level)")
      ->check(CLI::Range(-1, 7));
  cmd.add_option("--actors", o->actors, "actor processes (train.actors, 0: one per free core)")
      ->check(CLI::Range(0, 1024));
  cmd.add_flag("--resume", o->resume,
               "continue the run in --run-dir from its checkpoint, with the settings of its "
               "config.yaml for every key this command line leaves at its default");
  cmd.add_option("--init-from", o->init_from,
                 "start a new run from a policy file or checkpoint, e.g. "
                 "deploy/models/policy_128x72.ckpt (learner.init_from)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--seeds", o->seeds,
                 "one run per seed (comma-separated) into <run-dir>/seed-<S>, then seeds.md: "
                 "median and range of when each level passed")
      ->delimiter(',')
      ->check(CLI::Range(static_cast<std::int64_t>(0), static_cast<std::int64_t>(9e15)));
  cmd.add_flag(
      "--record", o->record,
      "record the run's DDS topics to <run-dir>/experience.db3 (navrl replay, learner --from-log)");
}

}  // namespace navrl::learner
