#pragma once
// B envs stepped in lockstep over preallocated row-major buffers (STYLE.md §8, envpool
// style), with auto-reset. The buffers are what the actor hands to inference and to the
// experience chunk without copies:
//   state_obs  [B][13]          float, sim/task.h layout (after any observation noise)
//   depth      [B][H][W]        float, normalised depth as observed (sim/depth_sensor.h)
//   clean_depth [B][H][W]       float, as rendered (the VAE's frames); depth when the sensor
//                               is ideal
//   reward     [B]              float, reward of the last step
//   terminated [B], truncated [B]  uint8, episode ended at the last step (collision/out of
//                                  bounds, or timeout)
// After step(), an env whose episode ended has already been reset: its state_obs/depth rows
// are the new episode's first observation, and finished() describes the episode that ended.
//
// Seeding (STYLE.md §9): env e of actor a in a run with seed s draws its episode seeds from
// an mt19937_64 seeded with mix(s, a, e); the same (s, a, e) repeat exactly.

#include <cstdint>
#include <memory>
#include <vector>

#include "actors/env.h"

namespace navrl::actors {

struct FinishedEpisode {
  std::uint32_t env_id = 0;
  sim::Outcome outcome = sim::Outcome::kNone;
  int length_steps = 0;
  double episode_return = 0;
  double final_goal_distance_m = 0;
  int level = 0;
  Eigen::Vector3d p_WG = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3f> trajectory_W;
};

// SplitMix64-style combination of (run seed, actor id, env id) into one 64-bit seed.
std::uint64_t mix_seed(std::uint64_t run_seed, std::uint64_t actor_id, std::uint64_t env_id);

class EnvPool {
 public:
  EnvPool(const EnvParams& params, int num_envs, std::uint64_t run_seed, std::uint32_t actor_id);

  void reset_all();
  // actions: [B][3] row-major.
  void step(const float* actions);
  void set_level(int level);
  void set_review_fraction(double fraction);  // EnvParams::review_fraction

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int image_width() const { return width_; }
  int image_height() const { return height_; }
  const float* state_obs() const { return state_obs_.data(); }
  const float* depth() const { return depth_.data(); }
  const float* clean_depth() const {
    return clean_depth_.empty() ? depth_.data() : clean_depth_.data();
  }
  const float* reward() const { return reward_.data(); }
  const std::uint8_t* terminated() const { return terminated_.data(); }
  const std::uint8_t* truncated() const { return truncated_.data(); }
  const std::vector<StepInfo>& infos() const { return infos_; }
  const std::vector<FinishedEpisode>& finished() const { return finished_; }
  Env& env(int i) { return *envs_[static_cast<std::size_t>(i)]; }

  std::uint64_t physics_ns() const;
  std::uint64_t render_ns() const;
  // Sums over the envs of Env's counters of the same names.
  std::uint64_t worlds_generated() const;
  std::uint64_t world_regenerations() const;
  std::uint64_t world_check_ns() const;

 private:
  void reset_env(std::size_t i);
  void copy_obs(std::size_t i);

  std::vector<std::unique_ptr<Env>> envs_;  // Env owns C handles: not movable
  std::vector<std::mt19937_64> seed_rngs_;
  int width_, height_;
  std::vector<float> state_obs_, depth_, clean_depth_, reward_;
  std::vector<std::uint8_t> terminated_, truncated_;
  std::vector<StepInfo> infos_;
  std::vector<FinishedEpisode> finished_;
};

}  // namespace navrl::actors
