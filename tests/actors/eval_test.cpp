// Evaluation: outcome counts of a scripted policy on layouts with known answers, determinism,
// the noise models' statistics, and the worker result format.
#include "actors/evaluator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "actors/ceres_planner.h"
#include "actors/env.h"
#include "sim/observation_layout.h"
#include "sim/scene.h"
#include "sim/task.h"

namespace navrl::actors {
namespace {

// A 16 x 8 m enclosure, spawn at x=-5, goal at x=+5; optionally a stone block filling the
// width at x=0 (no way around it).
std::string layout_file(bool wall) {
  const std::string path = ::testing::TempDir() + (wall ? "/eval_wall.yaml" : "/eval_open.yaml");
  std::ofstream f(path);
  f << "name: " << (wall ? "wall" : "open") << "\nsize: [16, 8]\nheight: 3.0\nmax_steps: 100\n"
    << "spawn: {position: [-5, 0, 1.5], yaw: 0}\ngoal: [5, 0, 1.5]\n";
  if (wall)
    f << "obstacles:\n  - {type: stone, position: [0, 0], yaw: 0, scale: [2, 12, 6]}\n";
  else
    f << "obstacles: []\n";
  return path;
}

SimConfig sim_for(const std::string& layout) {
  SimConfig s;
  s.layout = layout;
  s.layout_jitter_m = 0.5;
  return s;
}

TEST(Eval, StraightPolicyReachesAnOpenGoalAndHitsABlockingWall) {
  auto straight = make_straight_controller();
  const auto open = run_episodes(sim_for(layout_file(false)), *straight, 0, 6, 7, 3);
  ASSERT_EQ(open.size(), 6u);
  for (const EpisodeResult& r : open) {
    EXPECT_EQ(r.outcome, sim::Outcome::kTimeout) << "episode " << r.index;
    EXPECT_TRUE(r.goal_reached) << "episode " << r.index << " ended " << r.final_goal_distance_m
                                << " m away";
    // Within 1 m of a goal 10 m away at u_max = 1 m/s (the controller overshoots by a few
    // percent): more than 8 s.
    EXPECT_GT(r.time_to_goal_s, 8.0);
    EXPECT_GT(r.path_length_m, 9.0);
  }
  const auto wall = run_episodes(sim_for(layout_file(true)), *straight, 0, 6, 7, 3);
  ASSERT_EQ(wall.size(), 6u);
  for (const EpisodeResult& r : wall) {
    EXPECT_EQ(r.outcome, sim::Outcome::kCollision) << "episode " << r.index;
    EXPECT_FALSE(r.goal_reached);
    EXPECT_LT(r.trajectory_W.back().x(), 0.f);  // stopped in front of the wall at x = -1
  }
}

// A scripted controller with one constant command (action units).
class ConstantController : public EvalController {
 public:
  ConstantController(float u, float w, float r) : a_{u, w, r} {}
  void act(const float*, const float*, int n, float* actions) override {
    for (int i = 0; i < n; ++i) std::copy(a_, a_ + 3, actions + 3 * i);
  }

 private:
  float a_[3];
};

// The `mirrored` study (sim.mirror_world) flies the nominal episodes reflected: a symmetric
// controller flies them reflected too, one that always turns left does not.
TEST(Eval, TheMirroredStudyFliesTheNominalEpisodesReflected) {
  SimConfig nominal = sim_for("wall-door"), mirrored = nominal;
  mirrored.mirror_world = true;
  auto straight = make_straight_controller();
  const auto a = run_episodes(nominal, *straight, 0, 4, 7, 2);
  const auto b = run_episodes(mirrored, *straight, 0, 4, 7, 2);
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].outcome, b[i].outcome);
    EXPECT_NEAR(a[i].path_length_m, b[i].path_length_m, 1e-3);
    ASSERT_EQ(a[i].trajectory_W.size(), b[i].trajectory_W.size());
    EXPECT_NE(a[i].trajectory_W.front().y(), 0.f);  // the jitter moved the start off the axis
    for (std::size_t k = 0; k < a[i].trajectory_W.size(); ++k) {
      ASSERT_NEAR(b[i].trajectory_W[k].y(), -a[i].trajectory_W[k].y(), 1e-3) << "episode " << i;
      ASSERT_NEAR(b[i].trajectory_W[k].x(), a[i].trajectory_W[k].x(), 1e-3) << "episode " << i;
    }
  }
  ConstantController left(0.5f, 0.f, 0.3f);
  const auto l = run_episodes(nominal, left, 0, 1, 7, 1);
  const auto m = run_episodes(mirrored, left, 0, 1, 7, 1);
  ASSERT_GT(l[0].trajectory_W.size(), 10u);
  EXPECT_GT(std::abs(m[0].trajectory_W[10].y() + l[0].trajectory_W[10].y()), 0.1);
}

// policy.symmetric: the symmetrised GRU policy given the mirror image of every observation of a
// flight (state mirrored, depth flipped left-right) acts as the mirror image of its actions,
// step by step with both streams' states carried; the policy itself does not.
TEST(Eval, SymmetricPolicyActsOnMirroredObservationsAsTheMirroredActions) {
  const EvalPolicy p =
      load_eval_policy(std::string(NAVRL_SOURCE_DIR) + "/deploy/models/policy_128x72_gru.ckpt");
  SimConfig sim = p.config.sim;
  sim.layout = "wall-door";
  const EnvParams params = make_env_params(sim);
  static const sim::EmbreeDevice device;
  Env env(params, device);
  env.reset(11);
  const int h = params.camera.height, w = params.camera.width;
  auto sym = make_policy_controller(p, h, w, nets::EncoderPrecision::kFp32, true);
  auto sym_m = make_policy_controller(p, h, w, nets::EncoderPrecision::kFp32, true);
  auto plain = make_policy_controller(p, h, w, nets::EncoderPrecision::kFp32, false);
  auto plain_m = make_policy_controller(p, h, w, nets::EncoderPrecision::kFp32, false);
  std::vector<float> state_m(kStateDim), depth_m(static_cast<std::size_t>(h * w));
  float a[kActionDim], a_m[kActionDim], b[kActionDim], b_m[kActionDim];
  double plain_gap = 0;
  for (int t = 0; t < 40; ++t) {
    const EnvView view{0, t == 0, env.position_scale()};
    mirror_states(env.state_obs().data(), 1, state_m.data());
    flip_columns(env.depth().data(), 1, h, w, depth_m.data());
    for (EvalController* c : {sym.get(), sym_m.get(), plain.get(), plain_m.get()}) {
      c->observe(&view, 1);
    }
    sym->act(env.state_obs().data(), env.depth().data(), 1, a);
    sym_m->act(state_m.data(), depth_m.data(), 1, a_m);
    plain->act(env.state_obs().data(), env.depth().data(), 1, b);
    plain_m->act(state_m.data(), depth_m.data(), 1, b_m);
    for (int k = 0; k < kActionDim; ++k) {
      ASSERT_NEAR(a_m[k], kActionMirrorSign[static_cast<std::size_t>(k)] * a[k], 1e-6)
          << "step " << t << ", action " << k;
      plain_gap = std::max<double>(
          plain_gap, std::abs(b_m[k] - kActionMirrorSign[static_cast<std::size_t>(k)] * b[k]));
    }
    if (env.step(a).end.outcome != sim::Outcome::kNone) break;
  }
  EXPECT_GT(plain_gap, 1e-3) << "the policy itself is already symmetric: the test shows nothing";
}

// What a collision hit is reported from where it was: a wall flown into head-on is seen and
// ahead; a block backed into is outside the camera's view and behind; the ground sunk onto is
// below; and the result lines carry it to the eval report.
TEST(Eval, CollisionsSayWhatWasHitAndWhetherTheCameraSawIt) {
  auto straight = make_straight_controller();
  for (const EpisodeResult& r : run_episodes(sim_for(layout_file(true)), *straight, 0, 4, 7, 4)) {
    ASSERT_EQ(r.outcome, sim::Outcome::kCollision) << "episode " << r.index;
    EXPECT_TRUE(r.collision_seen);
    EXPECT_EQ(r.collision_with, "stone");
    EXPECT_LT(std::abs(r.collision_bearing_rad), 0.3);
    EXPECT_LT(std::abs(r.collision_elevation_rad), 0.3);
  }
  // A block filling the width 2 m behind the spawn (x in [-8, -7]).
  const std::string behind = ::testing::TempDir() + "/eval_behind.yaml";
  std::ofstream(behind) << "name: behind\nsize: [16, 8]\nheight: 3.0\nmax_steps: 100\n"
                        << "spawn: {position: [-5, 0, 1.5], yaw: 0}\ngoal: [5, 0, 1.5]\n"
                        << "obstacles:\n  - {type: stone, position: [-7.5, 0], yaw: 0, "
                           "scale: [1, 12, 6]}\n";
  ConstantController backwards(-1.0f, 0.0f, 0.0f);
  const auto back = run_episodes(sim_for(behind), backwards, 0, 4, 7, 4);
  for (const EpisodeResult& r : back) {
    ASSERT_EQ(r.outcome, sim::Outcome::kCollision) << "episode " << r.index;
    EXPECT_FALSE(r.collision_seen) << "episode " << r.index;
    EXPECT_EQ(r.collision_with, "stone");
    EXPECT_GT(std::abs(r.collision_bearing_rad), 2.8);
  }
  ConstantController down(0.0f, -1.0f, 0.0f);
  for (const EpisodeResult& r : run_episodes(sim_for(layout_file(false)), down, 0, 2, 7, 2)) {
    // (Seen or not depends on where the last step ends: the lowest rows see the ground just
    // ahead of the body within the margin below ~0.14 m.)
    ASSERT_EQ(r.outcome, sim::Outcome::kCollision) << "episode " << r.index;
    EXPECT_EQ(r.collision_with, "ground");
    EXPECT_LT(r.collision_elevation_rad, -1.2);
  }
  const EpisodeResult again = episode_from_line(episode_to_line(back[0]));
  EXPECT_EQ(again.collision_seen, back[0].collision_seen);
  EXPECT_EQ(again.collision_with, back[0].collision_with);
  EXPECT_EQ(again.collision_bearing_rad, back[0].collision_bearing_rad);
  EXPECT_EQ(again.collision_elevation_rad, back[0].collision_elevation_rad);
  EXPECT_EQ(episode_from_line(episode_to_line(EpisodeResult{})).collision_with, "");
}

const sim::EmbreeDevice& device() {
  static const sim::EmbreeDevice d;
  return d;
}

// A result line without the compute time (which no two runs share).
std::string line_of(EpisodeResult r) {
  r.act_ms = 0;
  return episode_to_line(r);
}

TEST(Eval, SameSeedsSameResultsWhateverTheBatching) {
  auto straight = make_straight_controller();
  SimConfig s = sim_for(layout_file(false));
  s.state_action_noise_std = 0.2;  // noise is drawn from each episode's own seed
  const auto a = run_episodes(s, *straight, 0, 5, 11, 5);
  const auto b = run_episodes(s, *straight, 0, 5, 11, 1);
  const auto c = run_episodes(s, *straight, 3, 2, 11, 2);  // episodes 3-4 alone
  ASSERT_EQ(a.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(line_of(a[i]), line_of(b[i]));
  EXPECT_EQ(line_of(a[3]), line_of(c[0]));
  EXPECT_EQ(line_of(a[4]), line_of(c[1]));
  const auto d = run_episodes(s, *straight, 0, 5, 12, 5);
  EXPECT_NE(line_of(a[0]), line_of(d[0]));
}

// The model-based baseline: where the straight line is blocked by ceiling-height columns
// (layout easy) it goes around them; it is deterministic; it stays within the action limits
// and reports its compute time.
TEST(CeresPlanner, GoesAroundWhatFlyingStraightHits) {
  SimConfig s;
  s.layout = "easy";
  s.envs_dir = std::string(NAVRL_SOURCE_DIR) + "/deploy/envs";
  s.layout_jitter_m = 1.0;
  auto planner = make_ceres_planner(make_env_params(s), PlannerConfig{});
  auto straight = make_straight_controller();
  const auto p = run_episodes(s, *planner, 0, 8, 5, 4);
  const auto q = run_episodes(s, *straight, 0, 8, 5, 4);
  int planner_goals = 0, straight_goals = 0;
  for (const EpisodeResult& r : p) {
    planner_goals += r.goal_reached;
    EXPECT_GT(r.act_ms, 0.0);
  }
  for (const EpisodeResult& r : q) straight_goals += r.goal_reached;
  EXPECT_GE(planner_goals, 6);
  EXPECT_GE(planner_goals, straight_goals + 4);
  // Same seeds, fresh planner: the same episodes (its memory restarts with each episode).
  auto again = make_ceres_planner(make_env_params(s), PlannerConfig{});
  const auto p2 = run_episodes(s, *again, 2, 2, 5, 1);
  EXPECT_EQ(line_of(p2[0]), line_of(p[2]));
  EXPECT_EQ(line_of(p2[1]), line_of(p[3]));
}

TEST(CeresPlanner, CommandsStayWithinTheActionLimits) {
  SimConfig s;
  s.layout = "medium";
  s.envs_dir = std::string(NAVRL_SOURCE_DIR) + "/deploy/envs";
  const EnvParams params = make_env_params(s);
  auto planner = make_ceres_planner(params, PlannerConfig{});
  Env env(params, device());
  env.reset(9);
  for (int k = 0; k < 30 && env.info().end.outcome == sim::Outcome::kNone; ++k) {
    const EnvView view{0, k == 0, env.position_scale()};
    float a[3];
    planner->observe(&view, 1);
    planner->act(env.state_obs().data(), env.depth().data(), 1, a);
    EXPECT_GE(a[0], -0.5f);
    for (float x : a) {
      EXPECT_LE(x, 1.0f);
      EXPECT_GE(x, -1.0f);
    }
    env.step(a);
  }
}

TEST(Eval, ResultLinesRoundTripAndBadLinesAreRefused) {
  auto straight = make_straight_controller();
  const auto r = run_episodes(sim_for(layout_file(false)), *straight, 4, 1, 3, 1);
  ASSERT_EQ(r.size(), 1u);
  const EpisodeResult back = episode_from_line(episode_to_line(r[0]));
  EXPECT_EQ(episode_to_line(back), episode_to_line(r[0]));
  EXPECT_EQ(back.index, 4);
  EXPECT_THROW(episode_from_line("1 2 3"), std::runtime_error);
  EXPECT_THROW(episode_from_line(episode_to_line(r[0]).substr(0, 200)), std::runtime_error);
}

TEST(EvalNoise, StateNoiseIsMultiplicativeUnitMeanStd02) {
  // Thesis §7.2.2: s_noisy = s * n, n ~ N(1, 0.2). Over ~2000 factors the sample mean has a
  // standard error of 0.0045 and the std one of ~0.003: tolerances are > 4 of them.
  SimConfig s;
  s.level = 1;
  s.state_action_noise_std = 0.2;
  Env env(make_env_params(s), device());
  std::vector<double> f;
  for (std::uint64_t seed = 0; seed < 600; ++seed) {  // ~4 non-zero states per reset
    env.reset(seed);
    const auto clean =
        sim::build_state_observation(env.body(), env.layout().p_WG, env.layout().size_x_m / 16.0);
    for (int i = 0; i < 13; ++i) {
      if (std::abs(clean[i]) > 0.05) f.push_back(env.state_obs()[i] / clean[i]);
    }
  }
  ASSERT_GT(f.size(), 1500u);
  double mean = 0, var = 0;
  for (double x : f) mean += x;
  mean /= static_cast<double>(f.size());
  for (double x : f) var += (x - mean) * (x - mean);
  const double sd = std::sqrt(var / static_cast<double>(f.size() - 1));
  EXPECT_NEAR(mean, 1.0, 0.02);
  EXPECT_NEAR(sd, 0.2, 0.015);
}

TEST(EvalNoise, DepthNoiseIsAdditiveZeroMeanStd005) {
  // Thesis §7.2.3: d_noisy = d + N(0, 0.05), kept in [0, 1]; measured on pixels far from
  // both bounds, where the clamp never acts (5 sigma).
  SimConfig s;
  s.level = 5;
  s.depth_noise = "gaussian";
  s.depth_noise_std = 0.05;
  Env env(make_env_params(s), device());
  std::vector<float> clean(env.depth().size());
  std::vector<double> d;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    env.reset(seed);
    env.camera().render(env.scene(), env.body().p_WB, env.body().q_WB, clean.data());
    for (std::size_t i = 0; i < clean.size(); ++i) {
      if (clean[i] > 0.3f && clean[i] < 0.7f) d.push_back(env.depth()[i] - clean[i]);
    }
    EXPECT_EQ(env.clean_depth(), clean);
  }
  ASSERT_GT(d.size(), 5000u);
  double mean = 0, var = 0;
  for (double x : d) mean += x;
  mean /= static_cast<double>(d.size());
  for (double x : d) var += (x - mean) * (x - mean);
  EXPECT_NEAR(mean, 0.0, 0.003);
  EXPECT_NEAR(std::sqrt(var / static_cast<double>(d.size() - 1)), 0.05, 0.003);
}

TEST(Eval, MissingOrForeignCheckpointIsRefusedClearly) {
  try {
    load_eval_policy(::testing::TempDir() + "/no_such.ckpt");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such.ckpt"), std::string::npos) << e.what();
  }
  const std::string junk = ::testing::TempDir() + "/junk.ckpt";
  std::ofstream(junk) << "not a checkpoint";
  try {
    load_eval_policy(junk);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a navrl sections file"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace navrl::actors
