// `navrl dataset` (thesis §6.1): drones flown with random velocity and yaw-rate commands
// through randomised worlds until they collide; every frame is kept with its horizontal
// flip (doubling the set, as the thesis did). K worker processes (ODE is single-threaded
// per process) each write a part file; the parent shows one progress line and merges them.
#include <unistd.h>

#include <csignal>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

#include "actors/dataset_command.h"
#include "actors/env.h"
#include "actors/env_pool.h"
#include "cli/app.h"
#include "data/depth_dataset.h"
#include "util/duration.h"
#include "util/sections.h"
#include "util/stop.h"
#include "util/subprocess.h"

namespace navrl::actors {
namespace {

namespace fs = std::filesystem;

struct DatasetOptions {
  std::int64_t frames = 20000;
  int workers = 2;
  std::string output = "runs/dataset/depth.h5";
  std::vector<int> levels = {2, 3, 4, 5, 6, 7};
  int worker_index = 0;       // dataset-worker only
  std::string progress_file;  // dataset-worker only
};

// The worker's frame count for the parent's progress line, renamed into place so the parent
// never reads a truncated file (which counted 0 and made the line's total jump back).
void write_progress(const std::string& path, std::uint64_t frames) {
  const std::string text = std::to_string(frames) + "\n";
  write_file_atomic(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

// One worker: random commands, held for 1-5 steps, biased forward so drones meet obstacles.
int run_worker(const Config& cfg, const DatasetOptions& o) {
  EnvParams params = make_env_params(cfg.sim);
  const sim::EmbreeDevice device;
  Env env(params, device);
  std::mt19937_64 rng(mix_seed(static_cast<std::uint64_t>(cfg.run.seed), 1000 + o.worker_index, 0));
  std::uniform_int_distribution<std::size_t> pick_level(0, o.levels.size() - 1);
  std::uniform_int_distribution<int> hold(1, 5);
  std::uniform_real_distribution<float> u(-1.f, 1.f);

  data::DatasetMeta meta;
  meta.width = params.camera.width;
  meta.height = params.camera.height;
  meta.preset = cfg.run.preset;
  meta.seed = static_cast<std::uint64_t>(cfg.run.seed);
  meta.levels = o.levels;
  meta.max_range_m = params.camera.max_range_m;
  meta.created_by = "navrl dataset worker " + std::to_string(o.worker_index);
  data::DepthDatasetWriter writer(o.output, meta);

  const int w = meta.width, h = meta.height;
  std::vector<float> flipped(static_cast<std::size_t>(w) * h);
  auto keep = [&](const std::vector<float>& depth, int level) {
    writer.append(depth.data(), level);
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) flipped[r * w + c] = depth[r * w + (w - 1 - c)];
    }
    writer.append(flipped.data(), level);
  };
  auto last_report = std::chrono::steady_clock::now();
  while (static_cast<std::int64_t>(writer.frames()) < o.frames && !stop_requested()) {
    const int level = o.levels[pick_level(rng)];
    env.set_level(level);
    env.reset(rng());
    keep(env.clean_depth(), level);
    float action[3] = {0, 0, 0};
    int held = 0;
    while (static_cast<std::int64_t>(writer.frames()) < o.frames && !stop_requested()) {
      if (held-- <= 0) {
        action[0] = 0.3f + 0.7f * std::abs(u(rng));  // forward, as a flying drone mostly is
        action[1] = 0.5f * u(rng);
        action[2] = u(rng);
        held = hold(rng);
      }
      const StepInfo& info = env.step(action);
      keep(env.clean_depth(), level);
      if (!o.progress_file.empty() &&
          std::chrono::steady_clock::now() - last_report > std::chrono::milliseconds(500)) {
        write_progress(o.progress_file, writer.frames());
        last_report = std::chrono::steady_clock::now();
      }
      if (info.end.outcome != sim::Outcome::kNone) break;  // collided, left or timed out
    }
  }
  writer.close();
  if (!o.progress_file.empty()) write_progress(o.progress_file, writer.frames());
  return stop_requested() ? 130 : 0;
}

std::int64_t read_progress(const std::string& path) {
  std::ifstream in(path);
  std::int64_t n = 0;
  in >> n;
  return n;
}

int run_dataset(const Config& cfg, const DatasetOptions& o,
                const std::vector<std::string>& config_args) {
  const fs::path out(o.output);
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  const std::string cfg_file =
      (fs::temp_directory_path() / ("navrl-dataset-" + std::to_string(getpid()) + ".yaml"))
          .string();
  save_config(cfg, cfg_file);
  std::vector<std::unique_ptr<ChildProcess>> workers;
  std::vector<std::string> parts, progress;
  std::string levels;
  for (std::size_t i = 0; i < o.levels.size(); ++i)
    levels += (i ? "," : "") + std::to_string(o.levels[i]);
  // Frames come in (frame, flip) pairs: never more workers than pairs.
  const int n_workers =
      static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(o.workers, o.frames / 2)));
  for (int k = 0; k < n_workers; ++k) {
    const std::int64_t share = o.frames / n_workers + (k < o.frames % n_workers ? 1 : 0);
    parts.push_back(o.output + ".part" + std::to_string(k));
    progress.push_back(parts.back() + ".progress");
    SpawnOptions spawn;
    spawn.quiet_stderr = true;
    spawn.pin_cpu = k % static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    workers.push_back(std::make_unique<ChildProcess>(
        std::vector<std::string>{cli::self_executable(), "dataset-worker", "--config", cfg_file,
                                 "--worker", std::to_string(k), "--frames", std::to_string(share),
                                 "--levels", levels, "-o", parts.back(), "--progress-file",
                                 progress.back()},
        spawn));
  }
  (void)config_args;
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    bool running = false;
    for (auto& w : workers) running |= w->running();
    std::int64_t done = 0;
    for (const auto& p : progress) done += read_progress(p);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double rate = s > 0 ? done / s : 0;
    std::cerr << "\rdataset: " << done << "/" << o.frames << " frames (" << std::fixed
              << std::setprecision(1) << 100.0 * done / o.frames << "%), " << std::setprecision(0)
              << rate << " frames/s, ETA "
              << format_duration(rate > 0 ? (o.frames - done) / rate : 0) << "      " << std::flush;
    if (!running) break;
    if (stop_requested()) {
      for (auto& w : workers) w->signal(SIGTERM);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  std::cerr << "\n";
  fs::remove(cfg_file);
  if (stop_requested()) {
    for (std::size_t k = 0; k < parts.size(); ++k) {
      fs::remove(parts[k]);
      fs::remove(parts[k] + ".partial");
      fs::remove(progress[k]);
    }
    std::cerr << "dataset: interrupted; nothing written\n";
    return 130;
  }
  for (std::size_t k = 0; k < workers.size(); ++k) {
    const int code = workers[k]->wait(std::chrono::milliseconds(0)).value_or(-1);
    if (code != 0) {
      throw std::runtime_error("dataset worker " + std::to_string(k) + " failed (exit " +
                               std::to_string(code) +
                               "); rerun it alone: navrl dataset --workers 1");
    }
  }
  data::merge_datasets(parts, o.output);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    fs::remove(parts[k]);
    fs::remove(progress[k]);
  }
  const data::DepthDatasetReader check(o.output);
  std::cout << "dataset: wrote " << o.output << ": " << check.frames() << " frames of "
            << check.meta().width << "x" << check.meta().height << " from levels " << levels << ", "
            << fs::file_size(o.output) / (1 << 20) << " MiB\n";
  save_config(cfg, (out.parent_path() / "dataset_config.yaml").string());
  return 0;
}

}  // namespace

void register_dataset_command(cli::CommandRegistry& registry) {
  auto o = std::make_shared<DatasetOptions>();
  CLI::App& cmd = registry.add(nullptr, "dataset",
                               "generate a depth dataset (HDF5) for VAE training, thesis §6.1",
                               [o](const Config& cfg) { return run_dataset(cfg, *o, {}); });
  cmd.add_option("--frames", o->frames, "frames to write (flips included)")
      ->check(CLI::Range(std::int64_t{2}, std::int64_t{1} << 40));
  cmd.add_option("--workers", o->workers, "worker processes (one world each)")
      ->check(CLI::Range(1, 256));
  cmd.add_option("--output,-o", o->output, "the HDF5 file to write");
  cmd.add_option("--levels", o->levels, "curriculum levels to draw worlds from")
      ->delimiter(',')
      ->check(CLI::Range(0, 7));

  auto w = std::make_shared<DatasetOptions>();
  CLI::App& worker = registry.add(
      nullptr, "dataset-worker", "one worker of 'navrl dataset' (internal)",
      [w](const Config& cfg) { return run_worker(cfg, *w); }, false);
  worker.add_option("--worker", w->worker_index)->required();
  worker.add_option("--frames", w->frames)->required();
  worker.add_option("--levels", w->levels)->delimiter(',');
  worker.add_option("--output,-o", w->output)->required();
  worker.add_option("--progress-file", w->progress_file);
  worker.group("");
}

}  // namespace navrl::actors
