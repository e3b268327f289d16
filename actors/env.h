#pragma once
// One navigation env: an ODE world with a quadrotor, an Embree depth camera and the task of
// sim/task.h. Single-threaded and batch-agnostic (STYLE.md §8); actors/env_pool.h steps
// many of them over preallocated buffers.
//
// Episode: reset(seed) draws a world (curriculum level or fixed layout) from the seed, a
// curriculum world redrawn until the solvability check passes (sim/solvability.h), and
// places the drone at rest at the spawn; each step(action) scales the action (DESIGN.md §4),
// runs 0.2 s of physics, renders depth and evaluates reward and episode end.

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "config/config.h"
#include "sim/depth_camera.h"
#include "sim/depth_sensor.h"
#include "sim/layout.h"
#include "sim/observation_layout.h"
#include "sim/ode_world.h"
#include "sim/quadrotor.h"
#include "sim/solvability.h"
#include "sim/task.h"

namespace navrl::actors {

// Everything an env needs, resolved once from the configuration.
struct EnvParams {
  sim::QuadrotorParams quad;
  sim::ControllerGains gains;
  sim::PhysicsParams physics;
  sim::CameraModel camera;
  sim::CameraMount mount;
  sim::ActionScale action_scale;
  sim::RewardParams reward;
  sim::CurriculumParams curriculum;
  bool normalize_position = true;
  double state_action_noise_std = 0.0;
  sim::DepthSensorParams sensor;  // what the camera reports (noise, latency)
  int level = 0;
  // Curriculum review (mixed-level sampling): this fraction of resets draws a level below
  // `level`, uniformly, so earlier skills keep being practised.
  double review_fraction = 0.0;
  bool fixed_layout = false;  // true: every episode uses `layout` (spawn/goal as in the file)
  double obstacle_cap_m = 0;  // sim.obstacle_cap_m (sim/scene.h)
  double obstacle_cap_fraction = 1;  // of the episodes, drawn at reset
  double layout_jitter_m = 0;        // fixed layouts: spawn/goal y, z moved per episode (seeded)
  bool mirror_world = false;         // every episode's world reflected, y -> -y (sim.mirror_world)
  sim::WorldLayout layout;
  // Curriculum worlds must pass this check or are regenerated (resolution 0: no check).
  sim::SolvabilityParams world_check;
};

// Throws config::ConfigError for a layout that cannot be loaded.
EnvParams make_env_params(const SimConfig& sim);

struct StepInfo {
  sim::RewardTerms reward;
  sim::EpisodeEnd end;
  double d_obst_m = 0;         // nearest obstacle seen by the camera [m]
  double clearance_m = 0;      // nearest seen obstacle point to the collision body [m]
  bool contact = false;        // ODE contact during the step
  double goal_distance_m = 0;  // |p_WB - p_WG| after the step [m]
  int step = 0;                // steps taken in this episode
};

class Env {
 public:
  Env(const EnvParams& params, const sim::EmbreeDevice& device);

  void reset(std::uint64_t seed);
  const StepInfo& step(const float* action3);
  // Changes the curriculum level used by the next reset (no effect for fixed layouts).
  void set_level(int level) { params_.level = level; }
  void set_review_fraction(double f) { params_.review_fraction = f; }

  const std::array<float, kStateDim>& state_obs() const { return state_obs_; }
  // The observed depth (after the sensor model) and the rendered one; the same image when
  // the sensor is ideal.
  const std::vector<float>& depth() const { return depth_; }
  const std::vector<float>& clean_depth() const { return sensor_.identity() ? depth_ : clean_; }
  const sim::BodyState& body() const { return body_; }
  const sim::WorldLayout& layout() const { return layout_; }
  // The obstacle cap of this episode's world (sim/scene.h): obstacle_cap_m or 0.
  double obstacle_cap_m() const { return cap_m_; }
  const StepInfo& info() const { return info_; }
  double episode_return() const { return episode_return_; }
  // p_WB at reset and after every step (for EpisodeEnd messages and top-down plots).
  const std::vector<Eigen::Vector3f>& trajectory() const { return trajectory_; }
  const EnvParams& params() const { return params_; }
  // state_obs()[0:3) times this is p_GB_B in metres (sim/task.h).
  double position_scale() const;
  const sim::DepthScene& scene() const { return scene_; }
  const sim::DepthCamera& camera() const { return camera_; }

  // Time spent in physics+control and in rendering since construction [ns].
  std::uint64_t physics_ns() const { return physics_ns_; }
  std::uint64_t render_ns() const { return render_ns_; }
  // Curriculum worlds generated since construction, how many of the draws before them were
  // thrown away as not provably solvable, and the time the checks took [ns].
  std::uint64_t worlds_generated() const { return worlds_generated_; }
  std::uint64_t world_regenerations() const { return world_regenerations_; }
  std::uint64_t world_check_ns() const { return world_check_ns_; }

 private:
  void observe();
  float* render_target() { return sensor_.identity() ? depth_.data() : clean_.data(); }

  EnvParams params_;
  sim::OdeWorld world_;
  sim::DepthScene scene_;
  sim::DepthCamera camera_;
  sim::WorldLayout layout_;
  double cap_m_ = 0;
  std::mt19937_64 rng_;
  sim::BodyState body_;
  std::array<float, kStateDim> state_obs_{};
  sim::DepthSensor sensor_;
  std::vector<float> depth_;
  std::vector<float> clean_;  // the rendered image, unless the sensor is ideal
  StepInfo info_;
  double episode_return_ = 0;
  std::vector<Eigen::Vector3f> trajectory_;
  std::uint64_t physics_ns_ = 0;
  std::uint64_t render_ns_ = 0;
  std::uint64_t worlds_generated_ = 0;
  std::uint64_t world_regenerations_ = 0;
  std::uint64_t world_check_ns_ = 0;
};

}  // namespace navrl::actors
