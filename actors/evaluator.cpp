#include "actors/evaluator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "actors/env.h"
#include "actors/env_pool.h"
#include "config/config_io.h"
#include "nets/encoder_inference.h"
#include "nets/net_blob.h"
#include "nets/policy_file.h"
#include "nets/policy_inference.h"
#include "nets/vae_inference.h"
#include "sim/observation_layout.h"
#include "sim/scene.h"
#include "util/sections.h"

namespace navrl::actors {

EvalPolicy load_eval_policy(const std::string& path) {
  EvalPolicy p;
  p.path = path;
  try {
    nets::PolicyFile f = nets::read_policy_file(path);
    p.policy = std::move(f.policy);
    const std::string arch = nets::blob_architecture(p.policy);
    if (nets::policy_rnn_units(arch) < 0) {
      throw std::runtime_error("its policy is for architecture '" + arch + "', expected '" +
                               nets::kPolicyArchitecture + "' or a GRU policy's ('" +
                               nets::policy_architecture(64) + "')");
    }
    config::Fields fields;
    p.config.describe(fields);
    config::apply_yaml_text(f.config_yaml, path + " (config)", fields);
    p.vae_model = std::move(f.vae_model);
    p.encoder =
        nets::encoder_blob_of(p.vae_model, p.config.sim.camera_height, p.config.sim.camera_width);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    throw std::runtime_error(what.rfind(path, 0) == 0 ? what
                                                      : "checkpoint '" + path + "': " + what);
  }
  return p;
}

namespace {

// One stream of the policy: the encoder's mu, the policy's mean and, for a GRU, a state per
// slot, zeroed when a slot starts an episode.
class PolicyStream {
 public:
  explicit PolicyStream(const std::vector<std::uint8_t>& blob) : policy_(blob) {}
  void observe(const EnvView* views, int n) {
    const std::size_t H = static_cast<std::size_t>(policy_.rnn_units());
    if (H == 0) return;
    slots_.assign(views, views + n);
    batch_hidden_.resize(static_cast<std::size_t>(n) * H);
    for (int i = 0; i < n; ++i) {
      const std::size_t slot = static_cast<std::size_t>(views[i].slot);
      if (slot_hidden_.size() < (slot + 1) * H) slot_hidden_.resize((slot + 1) * H, 0.f);
      float* h = slot_hidden_.data() + slot * H;
      if (views[i].episode_start) std::fill_n(h, H, 0.f);
      std::copy_n(h, H, batch_hidden_.data() + static_cast<std::size_t>(i) * H);
    }
  }
  // actions [n][3] = the policy's mean for state [n][13] and the latent mu [n][64].
  void act(const float* state, const float* latent, int n, float* actions) {
    obs_.resize(static_cast<std::size_t>(n) * kObsDim);
    value_.resize(static_cast<std::size_t>(n));
    assemble_observations(state, latent, n, obs_.data());
    const std::size_t H = static_cast<std::size_t>(policy_.rnn_units());
    if (H == 0) {
      policy_.act(obs_.data(), n, actions, value_.data());  // deterministic: the mean
      return;
    }
    if (slots_.size() != static_cast<std::size_t>(n)) {
      throw std::logic_error("PolicyController: act() on a batch that observe() did not see");
    }
    policy_.act(obs_.data(), n, actions, value_.data(), batch_hidden_.data());
    for (int i = 0; i < n; ++i) {
      std::copy_n(batch_hidden_.data() + static_cast<std::size_t>(i) * H, H,
                  slot_hidden_.data() + static_cast<std::size_t>(slots_[i].slot) * H);
    }
  }

 private:
  nets::PolicyInference policy_;
  std::vector<float> obs_, value_;
  std::vector<EnvView> slots_;                     // the batch observe() saw
  std::vector<float> slot_hidden_, batch_hidden_;  // recurrent state [slot][H], [batch][H]
};

// The checkpoint's policy. Symmetric: the mean of the policy and of its mirror image,
// a = (pi(o) + S pi(M o)) / 2 (sim/observation_layout.h), which flies the mirror image of a
// world as the mirror image of its flight; a GRU keeps a state for each of the two streams.
class PolicyController : public EvalController {
 public:
  PolicyController(const EvalPolicy& p, int h, int w, nets::EncoderPrecision precision,
                   bool symmetric)
      : encoder_(nets::make_fast_encoder(p.encoder, h, w, precision)),
        height_(h),
        width_(w),
        stream_(p.policy) {
    if (symmetric) mirror_ = std::make_unique<PolicyStream>(p.policy);
  }
  void observe(const EnvView* views, int n) override {
    stream_.observe(views, n);
    if (mirror_) mirror_->observe(views, n);
  }
  void act(const float* state, const float* depth, int n, float* actions) override {
    latent_.resize(static_cast<std::size_t>(n) * kLatentDim);
    encoder_->mu(depth, n, latent_.data());
    stream_.act(state, latent_.data(), n, actions);
    if (!mirror_) return;
    const std::size_t un = static_cast<std::size_t>(n);
    flipped_.resize(un * static_cast<std::size_t>(height_ * width_));
    flip_columns(depth, n, height_, width_, flipped_.data());
    encoder_->mu(flipped_.data(), n, latent_.data());
    mirror_state_.resize(un * kStateDim);
    mirror_states(state, n, mirror_state_.data());
    mirror_actions_.resize(un * kActionDim);
    mirror_->act(mirror_state_.data(), latent_.data(), n, mirror_actions_.data());
    symmetrise_actions(actions, mirror_actions_.data(), n);
  }

 private:
  std::unique_ptr<nets::EncoderInference> encoder_;
  int height_, width_;
  PolicyStream stream_;
  std::unique_ptr<PolicyStream> mirror_;  // symmetric only
  std::vector<float> latent_, flipped_, mirror_state_, mirror_actions_;
};

class StraightController : public EvalController {
 public:
  void act(const float* state, const float*, int n, float* actions) override {
    for (int i = 0; i < n; ++i) {
      // s[0:3) = p_GB_B: the goal lies at -p_GB_B in the body frame.
      const float* s = state + i * kStateDim;
      const float x = -s[0], y = -s[1], z = -s[2];
      const float heading = std::atan2(y, x);
      float* a = actions + i * kActionDim;
      a[0] = std::abs(heading) < 0.3f ? 1.f : 0.2f;
      a[1] = std::clamp(2.f * z, -1.f, 1.f);
      a[2] = std::clamp(2.f * heading, -1.f, 1.f);
    }
  }
};

}  // namespace

std::unique_ptr<EvalController> make_policy_controller(const EvalPolicy& p, int height, int width,
                                                       nets::EncoderPrecision precision,
                                                       bool symmetric) {
  return std::make_unique<PolicyController>(p, height, width, precision, symmetric);
}

std::unique_ptr<EvalController> make_straight_controller() {
  return std::make_unique<StraightController>();
}

namespace {
EpisodeResult finish(int index, const Env& env) {
  EpisodeResult r;
  r.index = index;
  const StepInfo& info = env.info();
  r.outcome = info.end.outcome;
  r.length_steps = info.step;
  r.episode_return = env.episode_return();
  r.final_goal_distance_m = info.goal_distance_m;
  r.goal_reached = sim::goal_reached(r.outcome, r.final_goal_distance_m);
  r.p_WG = env.layout().p_WG;
  r.trajectory_W = env.trajectory();
  const double dt = env.params().physics.step_s();
  for (std::size_t k = 0; k < r.trajectory_W.size(); ++k) {
    if (k > 0) r.path_length_m += (r.trajectory_W[k] - r.trajectory_W[k - 1]).norm();
    if (r.time_to_goal_s < 0 &&
        (r.trajectory_W[k].cast<double>() - r.p_WG).norm() <= sim::kGoalReachedRadius_m) {
      r.time_to_goal_s = static_cast<double>(k) * dt;
    }
  }
  if (r.outcome == sim::Outcome::kCollision) {
    r.collision_seen = info.clearance_m <= env.params().reward.d_collision_m;
    const sim::BodyState& b = env.body();
    const sim::NearestSurface hit = sim::nearest_surface(env.layout(), b.p_WB);
    r.collision_with = hit.what;
    const Eigen::Vector3d d_B = b.q_WB.normalized().inverse() * (hit.p_W - b.p_WB);
    r.collision_bearing_rad = std::atan2(d_B.y(), d_B.x());
    r.collision_elevation_rad = std::atan2(d_B.z(), d_B.head<2>().norm());
  }
  return r;
}
}  // namespace

std::vector<EpisodeResult> run_episodes(const SimConfig& sim, EvalController& controller, int first,
                                        int count, std::uint64_t seed, int batch) {
  const EnvParams params = make_env_params(sim);
  static const sim::EmbreeDevice device;
  const int n_envs = std::max(1, std::min(batch, count));
  std::vector<std::unique_ptr<Env>> envs;
  std::vector<int> episode(static_cast<std::size_t>(n_envs), -1);
  for (int i = 0; i < n_envs; ++i) envs.push_back(std::make_unique<Env>(params, device));
  const std::size_t px = static_cast<std::size_t>(params.camera.width) * params.camera.height;
  std::vector<EpisodeResult> results;
  int next = first;
  const int end = first + count;
  auto start = [&](int slot) {
    if (next >= end) {
      episode[static_cast<std::size_t>(slot)] = -1;
      return;
    }
    episode[static_cast<std::size_t>(slot)] = next;
    envs[static_cast<std::size_t>(slot)]->reset(
        mix_seed(seed, 0xE7A1, static_cast<std::uint64_t>(next)));
    ++next;
  };
  for (int i = 0; i < n_envs; ++i) start(i);
  std::vector<float> state, depth, actions;
  std::vector<int> active;
  std::vector<EnvView> views;
  std::vector<double> act_ms(static_cast<std::size_t>(n_envs), 0.0);
  while (true) {
    active.clear();
    for (int i = 0; i < n_envs; ++i) {
      if (episode[static_cast<std::size_t>(i)] >= 0) active.push_back(i);
    }
    if (active.empty()) break;
    const std::size_t n = active.size();
    state.resize(n * kStateDim);
    depth.resize(n * px);
    actions.resize(n * kActionDim);
    for (std::size_t k = 0; k < n; ++k) {
      const Env& e = *envs[static_cast<std::size_t>(active[k])];
      std::copy(e.state_obs().begin(), e.state_obs().end(),
                state.begin() + static_cast<long>(k * kStateDim));
      std::copy(e.depth().begin(), e.depth().end(), depth.begin() + static_cast<long>(k * px));
    }
    views.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Env& e = *envs[static_cast<std::size_t>(active[k])];
      views[k] = EnvView{active[k], e.info().step == 0, e.position_scale()};
    }
    const auto t0 = std::chrono::steady_clock::now();
    controller.observe(views.data(), static_cast<int>(n));
    controller.act(state.data(), depth.data(), static_cast<int>(n), actions.data());
    // Each env's share of the batch's compute time.
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
        static_cast<double>(n);
    for (std::size_t k = 0; k < n; ++k) {
      const int slot = active[k];
      act_ms[static_cast<std::size_t>(slot)] += ms;
      Env& e = *envs[static_cast<std::size_t>(slot)];
      const StepInfo& info = e.step(actions.data() + kActionDim * k);
      if (info.end.outcome != sim::Outcome::kNone) {
        results.push_back(finish(episode[static_cast<std::size_t>(slot)], e));
        results.back().act_ms = act_ms[static_cast<std::size_t>(slot)];
        act_ms[static_cast<std::size_t>(slot)] = 0;
        start(slot);
      }
    }
  }
  std::sort(results.begin(), results.end(),
            [](const EpisodeResult& a, const EpisodeResult& b) { return a.index < b.index; });
  return results;
}

std::string episode_to_line(const EpisodeResult& r) {
  std::ostringstream os;
  os << std::hexfloat << r.index << ' ' << static_cast<int>(r.outcome) << ' ' << r.length_steps
     << ' ' << r.episode_return << ' ' << r.final_goal_distance_m << ' ' << r.goal_reached << ' '
     << r.time_to_goal_s << ' ' << r.path_length_m << ' ' << r.p_WG.x() << ' ' << r.p_WG.y() << ' '
     << r.p_WG.z() << ' ' << r.act_ms << ' ' << r.collision_seen << ' '
     << (r.collision_with.empty() ? "-" : r.collision_with) << ' ' << r.collision_bearing_rad << ' '
     << r.collision_elevation_rad << ' ' << r.trajectory_W.size();
  for (const Eigen::Vector3f& p : r.trajectory_W)
    os << ' ' << p.x() << ' ' << p.y() << ' ' << p.z();
  return os.str();
}

EpisodeResult episode_from_line(const std::string& line) {
  std::istringstream is(line);
  EpisodeResult r;
  int outcome = 0;
  std::size_t n = 0;
  std::string t[10];
  auto num = [](const std::string& s) { return std::strtod(s.c_str(), nullptr); };
  if (!(is >> r.index >> outcome >> r.length_steps >> t[0] >> t[1] >> r.goal_reached >> t[2] >>
        t[3] >> t[4] >> t[5] >> t[6] >> t[7] >> r.collision_seen >> r.collision_with >> t[8] >>
        t[9] >> n) ||
      outcome < 0 || outcome > 3 || n > 100000) {
    throw std::runtime_error("malformed episode result line: '" + line.substr(0, 80) + "'");
  }
  r.outcome = static_cast<sim::Outcome>(outcome);
  r.episode_return = num(t[0]);
  r.final_goal_distance_m = num(t[1]);
  r.time_to_goal_s = num(t[2]);
  r.path_length_m = num(t[3]);
  r.p_WG = Eigen::Vector3d(num(t[4]), num(t[5]), num(t[6]));
  r.act_ms = num(t[7]);
  if (r.collision_with == "-") r.collision_with.clear();
  r.collision_bearing_rad = num(t[8]);
  r.collision_elevation_rad = num(t[9]);
  for (std::size_t k = 0; k < n; ++k) {
    std::string a, b, c;
    if (!(is >> a >> b >> c)) throw std::runtime_error("truncated trajectory in a result line");
    r.trajectory_W.emplace_back(static_cast<float>(num(a)), static_cast<float>(num(b)),
                                static_cast<float>(num(c)));
  }
  return r;
}

}  // namespace navrl::actors
