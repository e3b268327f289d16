#include "actors/env_pool.h"
#include "sim/observation_layout.h"

#include <algorithm>

namespace navrl::actors {
namespace {
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

const sim::EmbreeDevice& process_embree_device() {
  static const sim::EmbreeDevice device;  // one per process; Embree is thread-safe
  return device;
}
}  // namespace

std::uint64_t mix_seed(std::uint64_t run_seed, std::uint64_t actor_id, std::uint64_t env_id) {
  return splitmix64(splitmix64(splitmix64(run_seed) ^ actor_id) ^ (env_id * 0x632BE59BD9B4E019ULL));
}

EnvPool::EnvPool(const EnvParams& params, int num_envs, std::uint64_t run_seed,
                 std::uint32_t actor_id)
    : width_(params.camera.width), height_(params.camera.height) {
  const std::size_t b = static_cast<std::size_t>(num_envs);
  envs_.reserve(b);
  for (std::size_t i = 0; i < b; ++i) {
    envs_.push_back(std::make_unique<Env>(params, process_embree_device()));
    seed_rngs_.emplace_back(mix_seed(run_seed, actor_id, i));
  }
  state_obs_.assign(b * kStateDim, 0.f);
  depth_.assign(b * static_cast<std::size_t>(width_) * height_, 1.f);
  if (!envs_.empty() && &envs_[0]->clean_depth() != &envs_[0]->depth()) {
    clean_depth_.assign(depth_.size(), 1.f);
  }
  reward_.assign(b, 0.f);
  terminated_.assign(b, 0);
  truncated_.assign(b, 0);
  infos_.resize(b);
}

void EnvPool::copy_obs(std::size_t i) {
  const auto& s = envs_[i]->state_obs();
  std::copy(s.begin(), s.end(), state_obs_.begin() + static_cast<std::ptrdiff_t>(i * kStateDim));
  const auto& d = envs_[i]->depth();
  std::copy(d.begin(), d.end(), depth_.begin() + static_cast<std::ptrdiff_t>(i * d.size()));
  if (!clean_depth_.empty()) {
    const auto& c = envs_[i]->clean_depth();
    std::copy(c.begin(), c.end(), clean_depth_.begin() + static_cast<std::ptrdiff_t>(i * c.size()));
  }
}

void EnvPool::reset_env(std::size_t i) {
  envs_[i]->reset(seed_rngs_[i]());
  copy_obs(i);
}

void EnvPool::reset_all() {
  for (std::size_t i = 0; i < envs_.size(); ++i) reset_env(i);
}

void EnvPool::set_level(int level) {
  for (auto& e : envs_) e->set_level(level);
}

void EnvPool::set_review_fraction(double fraction) {
  for (auto& e : envs_) e->set_review_fraction(fraction);
}

void EnvPool::step(const float* actions) {
  finished_.clear();
  for (std::size_t i = 0; i < envs_.size(); ++i) {
    Env& e = *envs_[i];
    const StepInfo& info = e.step(actions + 3 * i);
    infos_[i] = info;
    reward_[i] = static_cast<float>(info.reward.total);
    terminated_[i] = info.end.terminated ? 1 : 0;
    truncated_[i] = info.end.truncated ? 1 : 0;
    if (info.end.outcome != sim::Outcome::kNone) {
      FinishedEpisode f;
      f.env_id = static_cast<std::uint32_t>(i);
      f.outcome = info.end.outcome;
      f.length_steps = info.step;
      f.episode_return = e.episode_return();
      f.final_goal_distance_m = info.goal_distance_m;
      f.level = e.layout().level;
      f.p_WG = e.layout().p_WG;
      f.trajectory_W = e.trajectory();
      finished_.push_back(std::move(f));
      reset_env(i);
    } else {
      copy_obs(i);
    }
  }
}

std::uint64_t EnvPool::physics_ns() const {
  std::uint64_t t = 0;
  for (const auto& e : envs_) t += e->physics_ns();
  return t;
}

std::uint64_t EnvPool::render_ns() const {
  std::uint64_t t = 0;
  for (const auto& e : envs_) t += e->render_ns();
  return t;
}

std::uint64_t EnvPool::worlds_generated() const {
  std::uint64_t n = 0;
  for (const auto& e : envs_) n += e->worlds_generated();
  return n;
}

std::uint64_t EnvPool::world_regenerations() const {
  std::uint64_t n = 0;
  for (const auto& e : envs_) n += e->world_regenerations();
  return n;
}

std::uint64_t EnvPool::world_check_ns() const {
  std::uint64_t t = 0;
  for (const auto& e : envs_) t += e->world_check_ns();
  return t;
}

}  // namespace navrl::actors
