// `navrl render` and `navrl bench sim`.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>

#include "actors/env_pool.h"
#include "actors/sim_commands.h"
#include "actors/topdown.h"
#include "cli/app.h"
#include "plot/plot.h"
#include "sim/depth_sensor.h"
#include "util/clock.h"
#include "util/json.h"
#include "util/stop.h"

namespace navrl::actors {
namespace {

void write_png(const std::string& path, const cv::Mat& img) {
  plot::write_png(path, img);
  std::cerr << "navrl: wrote " << path << "\n";
}

int run_render(const Config& cfg, std::uint64_t seed, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  const EnvParams params = make_env_params(cfg.sim);
  const sim::EmbreeDevice device;
  Env env(params, device);
  env.reset(seed);
  const sim::WorldLayout& layout = env.layout();
  const std::string stem =
      params.fixed_layout ? layout.name
                          : "level" + std::to_string(params.level) + "_seed" + std::to_string(seed);
  // The observed image (after sim.depth_noise), and the rendered one beside it if they differ.
  const auto depth_png = [&](const std::vector<float>& d, const std::string& suffix) {
    cv::Mat img = plot::colorize_depth(d.data(), params.camera.width, params.camera.height);
    // Small presets are upscaled so a person can see them; nearest keeps pixels honest.
    if (img.cols < 480) {
      cv::resize(img, img, cv::Size(), 480.0 / img.cols, 480.0 / img.cols, cv::INTER_NEAREST);
    }
    write_png((std::filesystem::path(out_dir) / (stem + suffix)).string(), img);
  };
  depth_png(env.depth(), "_depth.png");
  if (&env.depth() != &env.clean_depth()) depth_png(env.clean_depth(), "_depth_clean.png");
  write_png((std::filesystem::path(out_dir) / (stem + "_topdown.png")).string(),
            draw_topdown(layout));
  save_config(cfg, (std::filesystem::path(out_dir) / "config.yaml").string());
  std::cout << "layout " << stem << ": " << layout.obstacles.size() << " obstacles in "
            << layout.size_x_m << " x " << layout.size_y_m << " m, spawn ("
            << layout.p_WB_spawn.transpose() << "), goal (" << layout.p_WG.transpose()
            << "), d_obst at spawn "
            << sim::min_obstacle_distance(env.clean_depth().data(), params.camera) << " m\n";
  return 0;
}

struct SimBenchRow {
  std::string preset, dynamics;
  int width = 0, height = 0;
  double steps_per_s = 0, physics_ms = 0, render_ms = 0, render_fps = 0;
  int episodes = 0;
};

SimBenchRow bench_one(const Config& base, const std::string& preset, const std::string& dynamics,
                      int num_envs, int steps) {
  ConfigSources src;
  src.preset = preset;
  Config cfg = load_config(src);
  cfg.sim = base.sim;
  const Config preset_cfg = load_config(src);
  cfg.sim.camera_width = preset_cfg.sim.camera_width;
  cfg.sim.camera_height = preset_cfg.sim.camera_height;
  cfg.sim.dynamics = dynamics;
  cfg.sim.level = 5;
  cfg.sim.layout.clear();
  EnvPool pool(make_env_params(cfg.sim), num_envs, static_cast<std::uint64_t>(base.run.seed), 0);
  pool.reset_all();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::vector<float> actions(3 * static_cast<std::size_t>(num_envs));
  const std::uint64_t physics0 = pool.physics_ns(), render0 = pool.render_ns();
  const std::uint64_t t0 = steady_ns();
  SimBenchRow row;
  for (int t = 0; t < steps && !stop_requested(); ++t) {
    // Mostly forward flight with random turns: episodes last, like a learning policy's.
    for (int i = 0; i < num_envs; ++i) {
      actions[3 * i] = 0.5f + 0.5f * u(rng);
      actions[3 * i + 1] = 0.3f * u(rng);
      actions[3 * i + 2] = u(rng);
    }
    pool.step(actions.data());
    row.episodes += static_cast<int>(pool.finished().size());
  }
  const double wall_s = static_cast<double>(steady_ns() - t0) * 1e-9;
  const double env_steps = static_cast<double>(steps) * num_envs;
  row.preset = preset;
  row.dynamics = dynamics;
  row.width = cfg.sim.camera_width;
  row.height = cfg.sim.camera_height;
  row.steps_per_s = env_steps / wall_s;
  row.physics_ms = static_cast<double>(pool.physics_ns() - physics0) * 1e-6 / env_steps;
  row.render_ms = static_cast<double>(pool.render_ns() - render0) * 1e-6 / env_steps;
  row.render_fps = 1000.0 / row.render_ms;
  return row;
}

// Both renderers on the same frames: an env flying level-5 worlds (random mostly-forward
// commands, as bench_one), each frame rendered by the ray cast and by the rasteriser from the
// body pose. The ray cast's per-world BVH build is left out of its time.
struct RenderBenchRow {
  std::string preset;
  int width = 0, height = 0, frames = 0;
  double raycast_fps = 0, raster_fps = 0, differ_fraction = 0;
  // The sensor models (sim/depth_sensor.h, default parameters) on the rendered frames.
  double stereo_fps = 0, gaussian_fps = 0;
};

RenderBenchRow bench_render(const Config& base, const std::string& preset, int frames) {
  ConfigSources src;
  src.preset = preset;
  const Config preset_cfg = load_config(src);
  SimConfig sim = base.sim;
  sim.camera_width = preset_cfg.sim.camera_width;
  sim.camera_height = preset_cfg.sim.camera_height;
  sim.level = 5;
  sim.layout.clear();
  const EnvParams params = make_env_params(sim);
  const sim::EmbreeDevice device;
  Env env(params, device);
  const sim::DepthCamera ray(device, params.camera, env.camera().mount(),
                             sim::DepthRenderer::kRayCast);
  const sim::DepthCamera raster(device, params.camera, env.camera().mount(),
                                sim::DepthRenderer::kRaster);
  const std::size_t n = static_cast<std::size_t>(params.camera.width) * params.camera.height;
  std::vector<float> a(n), b(n);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::uint64_t seed = static_cast<std::uint64_t>(base.run.seed), ray_ns = 0, raster_ns = 0;
  std::uint64_t stereo_ns = 0, gaussian_ns = 0;
  std::mt19937_64 noise_rng(11);
  std::vector<std::uint8_t> scratch;
  std::size_t differ = 0;
  env.reset(seed);
  env.scene().handle();
  RenderBenchRow row;
  for (; row.frames < frames && !stop_requested(); ++row.frames) {
    const float action[3] = {0.5f + 0.5f * u(rng), 0.3f * u(rng), u(rng)};
    if (env.step(action).end.outcome != sim::Outcome::kNone) {
      env.reset(++seed);
      env.scene().handle();
    }
    const std::uint64_t t0 = steady_ns();
    ray.render(env.scene(), env.body().p_WB, env.body().q_WB, a.data());
    const std::uint64_t t1 = steady_ns();
    raster.render(env.scene(), env.body().p_WB, env.body().q_WB, b.data());
    const std::uint64_t t2 = steady_ns();
    ray_ns += t1 - t0;
    raster_ns += t2 - t1;
    for (std::size_t i = 0; i < n; ++i) differ += std::abs(a[i] - b[i]) > 1e-4f ? 1 : 0;
    a = b;
    const std::uint64_t t3 = steady_ns();
    sim::apply_stereo_noise(sim::StereoNoiseParams{}, params.camera, noise_rng, b.data(), scratch);
    const std::uint64_t t4 = steady_ns();
    sim::apply_gaussian_noise(0.05, noise_rng, a.data(), n);
    stereo_ns += t4 - t3;
    gaussian_ns += steady_ns() - t4;
  }
  row.stereo_fps = row.frames / (static_cast<double>(stereo_ns) * 1e-9);
  row.gaussian_fps = row.frames / (static_cast<double>(gaussian_ns) * 1e-9);
  row.preset = preset;
  row.width = params.camera.width;
  row.height = params.camera.height;
  row.raycast_fps = row.frames / (static_cast<double>(ray_ns) * 1e-9);
  row.raster_fps = row.frames / (static_cast<double>(raster_ns) * 1e-9);
  row.differ_fraction = static_cast<double>(differ) / (static_cast<double>(n) * row.frames);
  return row;
}

int run_bench_sim(const Config& cfg, int num_envs, int steps, const std::string& json) {
  std::vector<RenderBenchRow> renders;
  for (const char* preset : {"fast", "thesis"}) {
    std::cerr << "bench sim: render " << preset << " ...\n";
    renders.push_back(bench_render(cfg, preset, std::max(steps, 50)));
  }
  std::vector<SimBenchRow> rows;
  for (const char* preset : {"fast", "thesis"}) {
    for (const char* dynamics : {"rigid_body", "kinematic", "first_order"}) {
      std::cerr << "bench sim: " << preset << " " << dynamics << " ...\n";
      rows.push_back(bench_one(cfg, preset, dynamics, num_envs, steps));
    }
  }
  std::cout << "level-5 worlds, " << num_envs << " envs, " << steps
            << " steps each, one thread, no inference\n";
  std::cout << std::left << std::setw(8) << "preset" << std::setw(12) << "dynamics" << std::right
            << std::setw(10) << "image" << std::setw(14) << "env-steps/s" << std::setw(14)
            << "physics [ms]" << std::setw(13) << "render [ms]" << std::setw(13) << "render fps"
            << std::setw(10) << "episodes"
            << "\n"
            << std::fixed;
  for (const SimBenchRow& r : rows) {
    std::cout << std::left << std::setw(8) << r.preset << std::setw(12) << r.dynamics << std::right
              << std::setw(10) << (std::to_string(r.width) + "x" + std::to_string(r.height))
              << std::setprecision(0) << std::setw(14) << r.steps_per_s << std::setprecision(3)
              << std::setw(14) << r.physics_ms << std::setw(13) << r.render_ms
              << std::setprecision(0) << std::setw(13) << r.render_fps << std::setw(10)
              << r.episodes << "\n";
  }
  std::cout << "\nrendering, the same level-5 frames by both renderers, one thread; the "
               "stereo and gaussian (0.05) sensor models on them\n"
            << std::left << std::setw(8) << "preset" << std::right << std::setw(10) << "image"
            << std::setw(8) << "frames" << std::setw(16) << "ray cast fps" << std::setw(14)
            << "raster fps" << std::setw(10) << "speedup" << std::setw(26)
            << "pixels differing >1e-4" << std::setw(16) << "stereo fps" << std::setw(16)
            << "gaussian fps\n";
  for (const RenderBenchRow& r : renders) {
    std::cout << std::left << std::setw(8) << r.preset << std::right << std::setw(10)
              << (std::to_string(r.width) + "x" + std::to_string(r.height)) << std::setw(8)
              << r.frames << std::setprecision(0) << std::setw(16) << r.raycast_fps << std::setw(14)
              << r.raster_fps << std::setprecision(2) << std::setw(10)
              << r.raster_fps / r.raycast_fps << std::scientific << std::setprecision(1)
              << std::setw(25) << r.differ_fraction << std::fixed << std::setprecision(0)
              << std::setw(16) << r.stereo_fps << std::setw(16) << r.gaussian_fps << "\n";
  }
  if (!json.empty()) {
    auto find = [&](const std::string& p, const std::string& d) -> const SimBenchRow& {
      for (const SimBenchRow& r : rows) {
        if (r.preset == p && r.dynamics == d) return r;
      }
      throw std::logic_error("missing bench row");
    };
    JsonObject js;
    // render_fps_<preset> is the renderer envs use (the rasteriser), timed inside the pools.
    for (const RenderBenchRow& r : renders) {
      js.add("render_raycast_fps_" + r.preset, r.raycast_fps);
      js.add("render_raster_fps_" + r.preset, r.raster_fps);
      js.add("render_speedup_" + r.preset, r.raster_fps / r.raycast_fps);
      js.add("render_differ_fraction_" + r.preset, r.differ_fraction);
      js.add("depth_noise_stereo_fps_" + r.preset, r.stereo_fps);
      js.add("depth_noise_gaussian_fps_" + r.preset, r.gaussian_fps);
    }
    js.add("render_fps_thesis", find("thesis", "rigid_body").render_fps);
    js.add("render_fps_fast", find("fast", "rigid_body").render_fps);
    js.add("steps_per_s_fast_rigid", find("fast", "rigid_body").steps_per_s);
    js.add("steps_per_s_fast_kinematic", find("fast", "kinematic").steps_per_s);
    js.add("steps_per_s_thesis_rigid", find("thesis", "rigid_body").steps_per_s);
    js.add("steps_per_s_thesis_kinematic", find("thesis", "kinematic").steps_per_s);
    js.add("physics_ms_per_step", find("fast", "rigid_body").physics_ms);
    js.add("physics_ms_per_step_kinematic", find("fast", "kinematic").physics_ms);
    js.write(json);
    std::cerr << "bench sim: wrote " << json << "\n";
  }
  return 0;
}

}  // namespace

void register_sim_commands(cli::CommandRegistry& registry) {
  auto seed = std::make_shared<std::uint64_t>(0);
  auto out = std::make_shared<std::string>("runs/render");
  CLI::App& render = registry.add(
      nullptr, "render", "write a depth PNG from the spawn and a top-down map PNG of a world",
      [=](const Config& cfg) { return run_render(cfg, *seed, *out); });
  render.add_option("--seed", *seed, "world seed (curriculum levels)");
  render.add_option("--output-dir,-o", *out, "where the PNGs go");
  render.footer(
      "World: --set sim.level=L (0-7) or --set sim.layout=easy|medium|hard|"
      "hard-swapped|large|FILE.yaml");

  CLI::App& bench = registry.group("bench", "benchmarks that print a table (and --json)");
  auto envs = std::make_shared<int>(8);
  auto steps = std::make_shared<int>(100);
  auto json = std::make_shared<std::string>();
  CLI::App& sim = registry.add(
      &bench, "sim", "env-steps/s per core, physics vs rendering, both presets and modes",
      [=](const Config& cfg) { return run_bench_sim(cfg, *envs, *steps, *json); });
  sim.add_option("--envs", *envs, "envs per pool")->check(CLI::Range(1, 1024));
  sim.add_option("--steps", *steps, "pool steps per configuration")->check(CLI::Range(1, 1000000));
  sim.add_option("--json", *json, "also write a flat JSON object");
}

}  // namespace navrl::actors
