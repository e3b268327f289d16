#include "actors/env.h"

#include <algorithm>

#include "config/config_io.h"
#include "config/depth_sensor_config.h"
#include "sim/scene.h"
#include "util/clock.h"
#include "util/paths.h"

namespace navrl::actors {

EnvParams make_env_params(const SimConfig& s) {
  EnvParams p;
  p.physics.mode = s.dynamics == "kinematic"     ? sim::DynamicsMode::kKinematic
                   : s.dynamics == "first_order" ? sim::DynamicsMode::kFirstOrder
                                                 : sim::DynamicsMode::kRigidBody;
  if (!s.first_order_params.empty()) {
    try {
      p.physics.first_order = sim::read_first_order_params(s.first_order_params);
    } catch (const std::exception& e) {
      throw config::ConfigError("config error: key 'sim.first_order_params': value '" +
                                s.first_order_params + "' cannot be used: " + e.what());
    }
  }
  p.physics.dt_s = s.physics_dt_s;
  p.physics.substeps = s.substeps;
  p.camera.width = s.camera_width;
  p.camera.height = s.camera_height;
  p.camera.hfov_rad = s.camera_hfov_rad;
  p.camera.min_range_m = s.camera_min_range_m;
  p.camera.max_range_m = s.camera_max_range_m;
  p.mount.p_BC = Eigen::Vector3d(s.camera_x_m, 0.0, s.camera_z_m);
  p.mount.pitch_rad = s.camera_pitch_rad;
  p.action_scale = sim::ActionScale{s.u_max_mps, s.w_max_mps, s.r_max_radps};
  p.quad.body = sim::CollisionBody{s.body_length_m, s.body_width_m, s.body_height_m};
  p.reward.d_collision_m = s.collision_margin_m;
  p.reward.k_out_of_bounds = s.out_of_bounds_penalty;
  p.curriculum.spawn_z_min_m = s.spawn_z_min_m;
  p.curriculum.spawn_z_max_m = s.spawn_z_max_m;
  p.curriculum.wall_fraction = s.wall_fraction;
  p.curriculum.wall_opening_to_side_m = s.wall_opening_to_side_m;
  p.curriculum.wall_opening_off_line_m = s.wall_opening_off_line_m;
  // Obstacle heights: the level table, unless sim.obstacle_height forces one for all.
  const auto levels = parse_level_obstacle_heights(s.level_obstacle_height);
  if (!levels) {
    throw config::ConfigError("config error: key 'sim.level_obstacle_height': value '" +
                              s.level_obstacle_height + "' is not allowed");
  }
  for (int l = 0; l < sim::kNumLevels; ++l) {
    const std::string& h =
        s.obstacle_height == "auto" ? (*levels)[static_cast<std::size_t>(l)] : s.obstacle_height;
    p.curriculum.obstacle_height[static_cast<std::size_t>(l)] = sim::obstacle_height_from_name(h);
  }
  p.world_check.resolution_m = s.world_check_resolution_m;
  p.normalize_position = s.normalize_position;
  p.state_action_noise_std = s.state_action_noise_std;
  p.sensor = depth_sensor_params(s);
  p.level = s.level;
  p.layout_jitter_m = s.layout_jitter_m;
  p.mirror_world = s.mirror_world;
  p.obstacle_cap_m = s.obstacle_cap_m;
  p.obstacle_cap_fraction = s.obstacle_cap_fraction;
  if (!s.layout.empty()) {
    p.fixed_layout = true;
    try {
      const bool is_file = s.layout.find_first_of("/.") != std::string::npos;
      p.layout = is_file ? sim::load_layout(s.layout)
                         : sim::load_named_layout(s.layout, find_project_path(s.envs_dir));
    } catch (const std::exception& e) {
      throw config::ConfigError("config error: key 'sim.layout': value '" + s.layout +
                                "' cannot be used: " + e.what());
    }
    if (s.obstacle_height != "auto") {
      p.layout.obstacle_height = sim::obstacle_height_from_name(s.obstacle_height);
    }
  }
  return p;
}

Env::Env(const EnvParams& params, const sim::EmbreeDevice& device)
    : params_(params),
      world_(params.quad, params.gains),
      scene_(device),
      camera_(device, params.camera, params.mount),
      sensor_(params.sensor, params.camera),
      depth_(static_cast<std::size_t>(params.camera.width) * params.camera.height, 1.0f) {
  if (!sensor_.identity()) clean_.assign(depth_.size(), 1.0f);
}

double Env::position_scale() const {
  // DESIGN.md §4: positions scaled by the environment size relative to the 16 m first level.
  return params_.normalize_position ? layout_.size_x_m / 16.0 : 1.0;
}

void Env::reset(std::uint64_t seed) {
  rng_.seed(seed);
  int level = params_.level;
  if (!params_.fixed_layout && params_.review_fraction > 0 && level > 0) {
    // Drawn only when reviewing is on, so runs without it keep their random streams.
    if (std::uniform_real_distribution<double>(0, 1)(rng_) < params_.review_fraction) {
      level = std::uniform_int_distribution<int>(0, level - 1)(rng_);
    }
  }
  if (params_.fixed_layout) {
    layout_ = params_.layout;
  } else if (params_.world_check.resolution_m > 0) {
    const std::uint64_t t0 = steady_ns();
    sim::GeneratedWorld w = sim::generate_solvable_level(level, rng_, params_.curriculum,
                                                         params_.quad.body, params_.world_check);
    world_check_ns_ += steady_ns() - t0;
    layout_ = std::move(w.layout);
    world_regenerations_ += static_cast<std::uint64_t>(w.regenerations);
    ++worlds_generated_;
  } else {
    layout_ = sim::generate_level(level, rng_, params_.curriculum);
    ++worlds_generated_;
  }
  if (params_.fixed_layout && params_.layout_jitter_m > 0) {
    // Evaluation: the same world with a distribution of starts and goals (thesis figures
    // 7.8-7.19 show one), each drawn from the episode's seed.
    const double j = params_.layout_jitter_m;
    const double y_lim = layout_.size_y_m / 2 - params_.curriculum.wall_margin_m;
    std::uniform_real_distribution<double> dy(-j, j), dz(-std::min(j, 0.5), std::min(j, 0.5));
    for (Eigen::Vector3d* p : {&layout_.p_WB_spawn, &layout_.p_WG}) {
      p->y() = std::clamp(p->y() + dy(rng_), -y_lim, y_lim);
      p->z() = std::clamp(p->z() + dz(rng_), params_.curriculum.spawn_z_min_m,
                          params_.curriculum.spawn_z_max_m);
    }
  }
  // After the draws, so that a mirrored episode is the reflection of the unmirrored one.
  if (params_.mirror_world) layout_ = sim::mirror_layout(layout_);
  cap_m_ = params_.obstacle_cap_m;
  if (cap_m_ > 0 && params_.obstacle_cap_fraction < 1) {
    // Drawn only when some episodes go without, so other runs keep their random streams.
    if (std::uniform_real_distribution<double>(0, 1)(rng_) >= params_.obstacle_cap_fraction) {
      cap_m_ = 0;
    }
  }
  const sim::TriangleMesh mesh = sim::build_scene_mesh(layout_, cap_m_);
  world_.set_scene(mesh);
  scene_.set_mesh(mesh);
  world_.reset_drone(layout_.p_WB_spawn, layout_.spawn_yaw_rad);
  body_ = world_.state();
  info_ = StepInfo{};
  info_.goal_distance_m = (body_.p_WB - layout_.p_WG).norm();
  episode_return_ = 0;
  trajectory_.clear();
  trajectory_.push_back(body_.p_WB.cast<float>());
  sensor_.reset();
  const std::uint64_t t0 = steady_ns();
  camera_.render(scene_, body_.p_WB, body_.q_WB, render_target());
  render_ns_ += steady_ns() - t0;
  observe();
}

void Env::observe() {
  state_obs_ = sim::build_state_observation(body_, layout_.p_WG, position_scale());
  if (params_.state_action_noise_std > 0) {
    // Thesis §7.2.2: multiplicative N(1, sigma) on every state.
    std::normal_distribution<float> n(1.0f, static_cast<float>(params_.state_action_noise_std));
    for (float& x : state_obs_) x *= n(rng_);
  }
  if (!sensor_.identity()) sensor_.observe(clean_.data(), depth_.data(), rng_);
}

const StepInfo& Env::step(const float* action3) {
  float action[3] = {action3[0], action3[1], action3[2]};
  if (params_.state_action_noise_std > 0) {
    std::normal_distribution<float> n(1.0f, static_cast<float>(params_.state_action_noise_std));
    for (float& a : action) a *= n(rng_);
  }
  const sim::VelocityCommand cmd = sim::scale_action(action, params_.action_scale);

  const std::uint64_t t0 = steady_ns();
  const bool contact = world_.step(cmd, params_.physics);
  body_ = world_.state();
  const std::uint64_t t1 = steady_ns();
  camera_.render(scene_, body_.p_WB, body_.q_WB, render_target());
  const std::uint64_t t2 = steady_ns();
  physics_ns_ += t1 - t0;
  render_ns_ += t2 - t1;

  // d_obst and the clearance from the clean image: noise models corrupt the observation, not
  // the physics.
  const float* clean = clean_depth().data();
  const double d_obst = sim::min_obstacle_distance(clean, params_.camera);
  const double clearance =
      sim::min_body_clearance(clean, params_.camera, params_.mount.p_BC,
                              params_.mount.q_BC().toRotationMatrix(), params_.quad.body);
  info_.reward =
      sim::compute_reward(body_, layout_.p_WG, d_obst, clearance, contact, params_.reward);
  info_.d_obst_m = d_obst;
  info_.clearance_m = clearance;
  info_.contact = contact;
  info_.step += 1;
  info_.goal_distance_m = (body_.p_WB - layout_.p_WG).norm();
  const bool collision = sim::is_collision(contact, clearance, params_.reward);
  const sim::Bounds bounds{layout_.size_x_m / 2, layout_.size_y_m / 2, 0.0, layout_.height_m};
  info_.end = sim::check_episode_end(collision, sim::out_of_bounds(body_.p_WB, bounds), info_.step,
                                     layout_.max_steps);
  sim::add_end_penalty(info_.end, params_.reward, &info_.reward);
  episode_return_ += info_.reward.total;
  trajectory_.push_back(body_.p_WB.cast<float>());
  observe();
  return info_;
}

}  // namespace navrl::actors
