// The env and the pool: determinism, episode ends and collisions with every asset.
#include "actors/env.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "actors/env_pool.h"
#include "sim/scene.h"

namespace navrl::actors {
namespace {

EnvParams params_for(int level, const std::string& dynamics = "rigid_body") {
  SimConfig s;
  s.level = level;
  s.dynamics = dynamics;
  return make_env_params(s);
}

const sim::EmbreeDevice& device() {
  static const sim::EmbreeDevice d;
  return d;
}

std::vector<float> actions_for(int step, int n) {
  // A fixed, varied action sequence.
  std::vector<float> a(3 * static_cast<std::size_t>(n));
  for (int i = 0; i < 3 * n; ++i) a[i] = static_cast<float>(std::sin(0.37 * step + 1.3 * i));
  return a;
}

TEST(Env, SameSeedGivesIdenticalWorldsAndTrajectories) {
  Env a(params_for(5), device());
  Env b(params_for(5), device());
  a.reset(42);
  b.reset(42);
  ASSERT_EQ(a.layout().obstacles.size(), b.layout().obstacles.size());
  for (int t = 0; t < 20; ++t) {
    const auto act = actions_for(t, 1);
    a.step(act.data());
    b.step(act.data());
    ASSERT_EQ(a.state_obs(), b.state_obs()) << "step " << t;
    ASSERT_EQ(a.depth(), b.depth()) << "step " << t;
    ASSERT_EQ(a.info().reward.total, b.info().reward.total);
  }
}

TEST(Env, DifferentSeedsGiveDifferentWorlds) {
  Env a(params_for(5), device());
  Env b(params_for(5), device());
  a.reset(1);
  b.reset(2);
  EXPECT_NE(a.layout().obstacles[0].p_WO, b.layout().obstacles[0].p_WO);
  EXPECT_NE(a.depth(), b.depth());
}

TEST(Env, HoveringTimesOutAsTruncation) {
  Env env(params_for(1), device());
  env.reset(3);
  const float zero[3] = {0, 0, 0};
  StepInfo info;
  for (int t = 0; t < 100; ++t) {
    info = env.step(zero);
    if (t < 99) {
      ASSERT_EQ(info.end.outcome, sim::Outcome::kNone) << t;
    }
  }
  EXPECT_EQ(info.end.outcome, sim::Outcome::kTimeout);
  EXPECT_TRUE(info.end.truncated);
  EXPECT_FALSE(info.end.terminated);
  EXPECT_EQ(env.trajectory().size(), 101u);
}

// Climbing out of the top ends the episode out of bounds, and that step costs
// sim.out_of_bounds_penalty on top of its reward (0: nothing, the thesis), no other step does.
TEST(Env, ClimbingEndsOutOfBoundsWithItsPenalty) {
  for (const double penalty : {-2.0, 0.0, -5.0}) {
    SimConfig s;
    s.level = 1;
    s.out_of_bounds_penalty = penalty;
    Env env(make_env_params(s), device());
    env.reset(4);
    const float up[3] = {0, 1, 0};
    StepInfo info;
    for (int t = 0; t < 50 && info.end.outcome == sim::Outcome::kNone; ++t) {
      info = env.step(up);
      if (info.end.outcome == sim::Outcome::kNone) {
        ASSERT_EQ(info.reward.p_bounds, 0.0) << t;
      }
    }
    EXPECT_EQ(info.end.outcome, sim::Outcome::kOutOfBounds);
    EXPECT_TRUE(info.end.terminated);
    EXPECT_EQ(info.reward.p_bounds, penalty);
    const sim::RewardTerms& r = info.reward;
    EXPECT_NEAR(r.total,
                r.r_pos * (1 + r.r_vel + r.r_up + r.r_spin) + r.p_vel + r.p_depth + penalty, 1e-12);
  }
}

TEST(Env, BackingIntoAWallIsACollisionByContact) {
  // The camera looks forward, so only the ODE contact can see this one (thesis §5.1.1's
  // force sensor). Level 1 spawns 3 m from the -x wall facing +x.
  for (const char* dynamics : {"rigid_body", "kinematic", "first_order"}) {
    Env env(params_for(1, dynamics), device());
    env.reset(5);
    const float back[3] = {-1, 0, 0};
    StepInfo info;
    for (int t = 0; t < 40 && info.end.outcome == sim::Outcome::kNone; ++t) info = env.step(back);
    EXPECT_EQ(info.end.outcome, sim::Outcome::kCollision) << dynamics;
    EXPECT_TRUE(info.contact) << dynamics;
    EXPECT_GT(info.d_obst_m, 1.0) << dynamics;  // nothing close in view
  }
}

// sim.dynamics=first_order: the drone's forward speed follows the built-in first-order
// response to a step command (sim/first_order.h), the body stays upright, and it moves.
TEST(Env, FirstOrderModeFollowsItsModel) {
  Env env(params_for(0, "first_order"), device());
  env.reset(3);
  const sim::FirstOrderAxis a = sim::rigid_body_first_order().u;
  const Eigen::Vector3d start = env.body().p_WB;
  const float forward[3] = {0.8f, 0, 0};
  const std::vector<double> t{0.0}, c{0.8};
  const double p[4] = {a.gain, a.time_constant_s, a.dead_time_s, a.saturation};
  for (int k = 1; k <= 5; ++k) {
    env.step(forward);
    const double want = sim::first_order_advance(
        0.0, p, sim::CommandHold{t.data(), c.data(), 1, 0.0}, 0.0, 0.2 * k);
    const Eigen::Vector3d v_B = env.body().q_WB.conjugate() * env.body().v_WB_W;
    EXPECT_NEAR(v_B.x(), want, 1e-4) << k;
    EXPECT_NEAR((env.body().q_WB.toRotationMatrix().col(2) - Eigen::Vector3d::UnitZ()).norm(), 0,
                1e-9);
  }
  EXPECT_GT((env.body().p_WB - start).norm(), 0.3);
}

// One obstacle of `type` at the origin; the drone 3 m before it, aimed at a part of it.
class AssetCollision : public ::testing::TestWithParam<std::tuple<sim::AssetType, std::string>> {};

TEST_P(AssetCollision, FlyingIntoTheAssetEndsAsCollision) {
  const auto [type, dynamics] = GetParam();
  EnvParams p = params_for(0, dynamics);
  p.fixed_layout = true;
  p.layout.name = "collision";
  p.layout.size_x_m = 16;
  p.layout.size_y_m = 8;
  p.layout.max_steps = 100;
  sim::ObstacleSpec o;
  o.type = type;
  p.layout.obstacles = {o};
  // Find a height and lateral offset where a ray along +x from x = -3 hits the asset.
  const sim::TriangleMesh mesh = sim::build_obstacle_mesh(p.layout);
  sim::DepthScene scene(device());
  scene.set_mesh(mesh);
  sim::CameraModel probe;
  probe.width = 17;
  probe.height = 9;
  probe.hfov_rad = 0.01;  // a near-parallel bundle of rays
  sim::DepthCamera cam(device(), probe, sim::CameraMount{Eigen::Vector3d::Zero(), 0});
  std::vector<float> img(17 * 9);
  bool found = false;
  for (double z = 1.0; z <= 2.0 && !found; z += 0.1) {
    for (double y = 0.0; y <= 1.5 && !found; y += 0.05) {
      cam.render_from(scene, Eigen::Vector3d(-3, y, z), Eigen::Quaterniond::Identity(), img.data());
      bool all_hit = true;
      for (float d : img) all_hit &= d < 0.5f;
      if (all_hit) {
        p.layout.p_WB_spawn = Eigen::Vector3d(-3, y, z);
        found = true;
      }
    }
  }
  ASSERT_TRUE(found) << "no aim point found for " << sim::asset_name(type);
  p.layout.p_WG = Eigen::Vector3d(6, p.layout.p_WB_spawn.y(), p.layout.p_WB_spawn.z());
  Env env(p, device());
  env.reset(0);
  const float forward[3] = {1, 0, 0};
  sim::Outcome outcome = sim::Outcome::kNone;
  for (int t = 0; t < 40 && outcome == sim::Outcome::kNone; ++t)
    outcome = env.step(forward).end.outcome;
  EXPECT_EQ(outcome, sim::Outcome::kCollision) << sim::asset_name(type) << " " << dynamics;
  EXPECT_LT(env.body().p_WB.x(), 0.0);  // stopped before passing the obstacle
}

INSTANTIATE_TEST_SUITE_P(
    EveryAsset, AssetCollision,
    ::testing::Combine(::testing::Values(sim::AssetType::kFence, sim::AssetType::kPineTree,
                                         sim::AssetType::kUArch, sim::AssetType::kChair,
                                         sim::AssetType::kStone, sim::AssetType::kPyramid),
                       ::testing::Values("rigid_body", "kinematic")));

// A fence across the corridor at x = 0 and the drone aimed at the middle of one of its
// openings: the posts stand at y = -0.96, -0.48, 0, 0.48, 0.96 (0.08 m square), so the gap
// between the middle two is y in [0.04, 0.44], 0.40 m wide, centred at 0.24; the two lower
// rails leave z in [0.44, 0.91]. At asset height, so only the geometry of the fence matters.
EnvParams fence_gap_params(const sim::CollisionBody& body, double margin_m) {
  EnvParams p = params_for(0, "kinematic");  // exact, level flight along the command
  p.quad.body = body;
  p.reward.d_collision_m = margin_m;
  p.fixed_layout = true;
  p.layout.name = "fence";
  p.layout.size_x_m = 16;
  p.layout.size_y_m = 8;
  p.layout.max_steps = 100;
  p.layout.obstacle_height = sim::ObstacleHeight::kAsset;
  sim::ObstacleSpec fence;
  fence.type = sim::AssetType::kFence;
  p.layout.obstacles = {fence};
  p.layout.p_WB_spawn = Eigen::Vector3d(-3, 0.24, 0.675);
  p.layout.p_WG = Eigen::Vector3d(3, 0.24, 0.675);
  return p;
}

TEST(Env, TheFenceCannotBeFlownThrough) {
  // The 0.5 m airframe box is wider than the 0.40 m gap: ODE contact stops it at the posts
  // (margin 0, so the depth rule cannot be what ends it).
  Env env(fence_gap_params(sim::CollisionBody{}, 0.0), device());
  env.reset(0);
  const float forward[3] = {1, 0, 0};
  StepInfo info;
  for (int t = 0; t < 60 && info.end.outcome == sim::Outcome::kNone; ++t) info = env.step(forward);
  EXPECT_EQ(info.end.outcome, sim::Outcome::kCollision);
  EXPECT_TRUE(info.contact);
  // Stopped with its front face at the posts' front face (x = -0.04): centre near -0.29.
  EXPECT_LT(env.body().p_WB.x(), -0.2);
  // The same flight with a 0.3 m body (the old 0.15 m sphere's size) goes through to the goal
  // side: the test would fail if the fence had openings the real airframe fits.
  Env small(fence_gap_params(sim::CollisionBody{0.3, 0.3, 0.15}, 0.0), device());
  small.reset(0);
  info = StepInfo{};
  for (int t = 0; t < 35 && info.end.outcome == sim::Outcome::kNone; ++t) {
    info = small.step(forward);
  }
  EXPECT_EQ(info.end.outcome, sim::Outcome::kNone);
  EXPECT_GT(small.body().p_WB.x(), 0.5);
}

TEST(Env, PostsSeenWithinTheMarginOfTheRotorsEndTheEpisodeBeforeContact) {
  // With the 0.2 m collision margin (thesis d_collision, from the body surface), the posts
  // ahead end the flight while the body is still clear of them.
  Env env(fence_gap_params(sim::CollisionBody{}, 0.2), device());
  env.reset(0);
  const float forward[3] = {1, 0, 0};
  StepInfo info;
  for (int t = 0; t < 60 && info.end.outcome == sim::Outcome::kNone; ++t) info = env.step(forward);
  EXPECT_EQ(info.end.outcome, sim::Outcome::kCollision);
  EXPECT_FALSE(info.contact);
  EXPECT_LE(info.clearance_m, 0.2);
  EXPECT_GT(info.d_obst_m, info.clearance_m);  // measured from the camera inside the body
}

TEST(Env, ASensorModelCorruptsTheObservationButNotTheTask) {
  // The same episode with an ideal and a stereo sensor: identical physics, rewards and
  // clearances (they come from the rendered image), different observed depth.
  SimConfig s;
  s.level = 3;
  Env ideal(make_env_params(s), device());
  s.depth_noise = "stereo";
  Env noisy(make_env_params(s), device());
  ideal.reset(5);
  noisy.reset(5);
  EXPECT_EQ(&ideal.clean_depth(), &ideal.depth());
  for (int t = 0; t < 20; ++t) {
    const std::vector<float> a = actions_for(t, 1);
    const StepInfo& i = ideal.step(a.data());
    const StepInfo& n = noisy.step(a.data());
    ASSERT_EQ(i.reward.total, n.reward.total) << "step " << t;
    ASSERT_EQ(i.clearance_m, n.clearance_m) << "step " << t;
    ASSERT_EQ(ideal.depth(), noisy.clean_depth()) << "step " << t;
    ASSERT_NE(noisy.depth(), noisy.clean_depth()) << "step " << t;
    if (i.end.outcome != sim::Outcome::kNone) break;
  }
  EnvPool pool(make_env_params(s), 2, 1, 0);
  pool.reset_all();
  EXPECT_NE(pool.clean_depth(), pool.depth());
  EXPECT_EQ(std::vector<float>(pool.clean_depth(), pool.clean_depth() + noisy.depth().size()),
            pool.env(0).clean_depth());
}

TEST(Env, CurriculumWorldsAreCountedWithTheirRegenerations) {
  EnvParams p = params_for(3);
  Env env(p, device());
  for (std::uint64_t seed = 0; seed < 3; ++seed) env.reset(seed);
  EXPECT_EQ(env.worlds_generated(), 3u);
  EXPECT_GT(env.world_check_ns(), 0u);
  // Level-5 obstacles 4-5x their size wall the 10 m wide world off often: the env redraws
  // those (sim/solvability_test.cpp counts 6 in 10 such worlds).
  p = params_for(5);
  p.curriculum.scale_min = 4.0;
  p.curriculum.scale_max = 5.0;
  Env walled(p, device());
  for (std::uint64_t seed = 0; seed < 10; ++seed) walled.reset(seed);
  EXPECT_EQ(walled.worlds_generated(), 10u);
  EXPECT_GT(walled.world_regenerations(), 0u);
}

TEST(Env, ObstacleCapsAreDrawnPerEpisodeAndChangeOnlyTheImage) {
  EnvParams open_p = params_for(5), capped_p = params_for(5), mixed_p = params_for(5);
  capped_p.obstacle_cap_m = 1.0;
  mixed_p.obstacle_cap_m = 1.0;
  mixed_p.obstacle_cap_fraction = 0.5;
  Env open(open_p, device()), capped(capped_p, device()), mixed(mixed_p, device());
  int mixed_capped = 0, images_differ = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    open.reset(seed);
    capped.reset(seed);
    mixed.reset(seed);
    // With every episode capped nothing is drawn: the same world, spawn and state.
    EXPECT_EQ(capped.obstacle_cap_m(), 1.0);
    EXPECT_EQ(open.obstacle_cap_m(), 0.0);
    ASSERT_EQ(capped.layout().obstacles.size(), open.layout().obstacles.size());
    EXPECT_EQ(capped.layout().obstacles[0].p_WO, open.layout().obstacles[0].p_WO);
    EXPECT_EQ(capped.state_obs(), open.state_obs());
    images_differ += capped.depth() != open.depth();
    EXPECT_TRUE(mixed.obstacle_cap_m() == 0.0 || mixed.obstacle_cap_m() == 1.0);
    mixed_capped += mixed.obstacle_cap_m() > 0;
  }
  EXPECT_GT(images_differ, 0);  // some spawn views reach above the 3 m bound
  EXPECT_GT(mixed_capped, 10);
  EXPECT_LT(mixed_capped, 30);
  // Flown the same way, capped and open worlds give the same physics and rewards.
  open.reset(7);
  capped.reset(7);
  for (int t = 0; t < 30 && !open.info().end.terminated; ++t) {
    const auto act = actions_for(t, 1);
    open.step(act.data());
    capped.step(act.data());
    ASSERT_EQ(open.state_obs(), capped.state_obs()) << "step " << t;
    ASSERT_EQ(open.info().end.outcome, capped.info().end.outcome) << "step " << t;
    ASSERT_EQ(open.info().reward.total, capped.info().reward.total) << "step " << t;
  }
}

// sim.mirror_world flies each episode's reflection (y -> -y), and the simulator is symmetric
// under it: the reflected flight of the reflected world sees the mirrored state and the
// image flipped left-right (what ppo.mirror_coef's loss relies on). wall-door has only
// mirror-symmetric assets (fences, a U-arch); the jitter moves the start off the axis.
TEST(Env, TheReflectedWorldFlownReflectedGivesTheMirroredObservations) {
  SimConfig s;
  s.layout = "wall-door";
  s.layout_jitter_m = 1.0;
  EnvParams plain_p = make_env_params(s);
  s.mirror_world = true;
  Env plain(plain_p, device()), mirrored(make_env_params(s), device());
  const int W = plain_p.camera.width, H = plain_p.camera.height;
  for (std::uint64_t seed : {3u, 4u}) {
    plain.reset(seed);
    mirrored.reset(seed);
    EXPECT_EQ(mirrored.layout().p_WB_spawn.y(), -plain.layout().p_WB_spawn.y());
    EXPECT_NE(plain.layout().p_WB_spawn.y(), 0.0);
    std::vector<float> flipped(plain.depth().size());
    for (int t = 0; t < 25 && !plain.info().end.terminated; ++t) {
      std::vector<float> act = actions_for(t, 1), act_m = act;
      act_m[2] = -act[2];  // yaw rate
      plain.step(act.data());
      mirrored.step(act_m.data());
      std::array<float, kStateDim> expect{};
      mirror_states(plain.state_obs().data(), 1, expect.data());
      for (int i = 0; i < kStateDim; ++i) {
        ASSERT_NEAR(mirrored.state_obs()[i], expect[i], 1e-4)
            << "seed " << seed << " step " << t << " state index " << i;
      }
      flip_columns(plain.depth().data(), 1, H, W, flipped.data());
      int differ = 0;
      for (std::size_t k = 0; k < flipped.size(); ++k) {
        differ += std::abs(flipped[k] - mirrored.depth()[k]) > 1e-3f;
      }
      EXPECT_LE(differ, W * H / 200) << "seed " << seed << " step " << t;  // 0.5 %: edge pixels
      ASSERT_NEAR(mirrored.info().reward.total, plain.info().reward.total, 1e-4);
      ASSERT_EQ(mirrored.info().end.outcome, plain.info().end.outcome);
    }
  }
}

TEST(EnvPool, RepeatsExactlyForTheSameSeedsAndAutoResets) {
  EnvPool a(params_for(3), 3, 11, 2);
  EnvPool b(params_for(3), 3, 11, 2);
  EnvPool c(params_for(3), 3, 11, 3);  // another actor id
  a.reset_all();
  b.reset_all();
  c.reset_all();
  int finished = 0;
  for (int t = 0; t < 60; ++t) {
    const auto act = actions_for(t, 3);
    a.step(act.data());
    b.step(act.data());
    c.step(act.data());
    for (int i = 0; i < 3 * 13; ++i) ASSERT_EQ(a.state_obs()[i], b.state_obs()[i]);
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(a.reward()[i], b.reward()[i]);
      ASSERT_EQ(a.terminated()[i], b.terminated()[i]);
    }
    for (const FinishedEpisode& f : a.finished()) {
      ++finished;
      EXPECT_EQ(f.trajectory_W.size(), static_cast<std::size_t>(f.length_steps) + 1);
      // Auto-reset: that env now starts a new episode at its spawn.
      EXPECT_EQ(a.env(static_cast<int>(f.env_id)).info().step, 0);
    }
  }
  EXPECT_GT(finished, 0);  // random actions end some episodes within 60 steps
  bool differs = false;
  for (int i = 0; i < 3 * 13; ++i) differs |= a.state_obs()[i] != c.state_obs()[i];
  EXPECT_TRUE(differs);
}

TEST(EnvPool, SeedsDependOnRunActorAndEnv) {
  EXPECT_EQ(mix_seed(1, 2, 3), mix_seed(1, 2, 3));
  EXPECT_NE(mix_seed(1, 2, 3), mix_seed(1, 2, 4));
  EXPECT_NE(mix_seed(1, 2, 3), mix_seed(1, 3, 3));
  EXPECT_NE(mix_seed(1, 2, 3), mix_seed(2, 2, 3));
}

}  // namespace
}  // namespace navrl::actors
