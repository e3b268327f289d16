#include "sim/task.h"
#include "sim/observation_layout.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace navrl::sim {
namespace {

// Every expected reward below is a closed-form expression in doubles; the only rounding is
// that of the quaternion -> rotation matrix (~1e-16), so 1e-12 is a generous tolerance.
constexpr double kRewardTol = 1e-12;
// Observations are floats: ~1e-7 relative rounding on values of order 1-10.
constexpr float kObsTol = 1e-6f;
constexpr double kPi = 3.14159265358979323846;

BodyState hovering_at(const Eigen::Vector3d& p_WB) {
  BodyState s;
  s.p_WB = p_WB;
  return s;
}

Eigen::Quaterniond about(const Eigen::Vector3d& axis, double angle_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle_rad, axis));
}

// ---------------------------------------------------------------------------------------------
// Reward (thesis eq. 5.1-5.8, table 5.1)

TEST(Reward, IsEightAtTheGoalHoveringUpright) {
  // Thesis §5.1.1: R_max = K_pos + K_pos (K_vel + K_up + K_spin) = 2 + 2 (1 + 1 + 1) = 8.
  const Eigen::Vector3d p_WG(1.0, -2.0, 1.5);
  const RewardTerms t = compute_reward(hovering_at(p_WG), p_WG, 10.0, 10.0, false, RewardParams{});
  EXPECT_EQ(t.r_pos, 2.0);
  EXPECT_EQ(t.r_vel, 1.0);
  EXPECT_EQ(t.r_up, 1.0);
  EXPECT_EQ(t.r_spin, 1.0);
  EXPECT_EQ(t.p_vel, 0.0);
  EXPECT_EQ(t.p_depth, 0.0);
  EXPECT_EQ(t.p_collision, 0.0);
  EXPECT_EQ(t.total, 8.0);
}

TEST(Reward, EveryTermThreeMetresOutFlyingBackwardNearAnObstacle) {
  // Body yawed +90 deg (x_B = +y_W, y_B = -x_W), so R_WB (x, y, z) = (-y, x, z).
  BodyState s;
  s.q_WB = yaw_rotation(kPi / 2);
  // Offset p_WB - p_WG = (1, 2, 2): |p| = sqrt(1 + 4 + 4) = 3.
  const Eigen::Vector3d p_WG(5.0, 0.0, 0.5);
  s.p_WB = Eigen::Vector3d(6.0, 2.0, 2.5);
  // Wanted body velocity v_B = (u, v, w) = (-0.5, 0, 0.2) (backward and up), so in W:
  // R_WB v_B = (0, -0.5, 0.2). A world-frame reading would see u = 0 and miss the backing.
  s.v_WB_W = Eigen::Vector3d(0.0, -0.5, 0.2);
  // Roll and pitch rates must not enter R_spin; only the body-z rate r = 0.5 does.
  s.w_WB_B = Eigen::Vector3d(0.3, -0.2, 0.5);
  const RewardTerms t = compute_reward(s, p_WG, 0.6, 0.45, false, RewardParams{});

  EXPECT_NEAR(t.r_pos, 0.5, kRewardTol);               // 2 / (1 + 3)
  const double r_vel = 1.0 / (1.0 + std::sqrt(0.29));  // |v| = sqrt(0.25 + 0.04)
  EXPECT_NEAR(t.r_vel, r_vel, kRewardTol);
  EXPECT_NEAR(t.r_up, 1.0, kRewardTol);    // yaw only: z_W(B) = 1
  EXPECT_NEAR(t.r_spin, 0.8, kRewardTol);  // 1 / (1 + 0.5^2)
  // -0.1 * 0.2^2 + (-0.01) * (-0.5)^2 = -0.004 - 0.0025.
  EXPECT_NEAR(t.p_vel, -0.0065, kRewardTol);
  EXPECT_NEAR(t.p_depth, -0.016, kRewardTol);  // -0.1 * (1.0 - 0.6)^2
  EXPECT_EQ(t.p_collision, 0.0);               // clearance 0.45 m > 0.2 m, no contact
  // 0.5 + 0.5 (r_vel + 1 + 0.8) - 0.0065 - 0.016 = 1.70249 for r_vel = 0.649975.
  EXPECT_NEAR(t.total, 0.5 + 0.5 * (r_vel + 1.8) - 0.0225, kRewardTol);
}

TEST(Reward, EveryTermUpsideDown) {
  // Pitched 180 deg about y: R_WB = diag(-1, 1, -1), so the body z axis points down,
  // z_W(B) = -1, and world-forward flight v_W = (1, 0, 0.4) is body-backward:
  // v_B = R_WB^T v_W = (-1, 0, -0.4).
  BodyState s;
  s.q_WB = about(Eigen::Vector3d::UnitY(), kPi);
  const Eigen::Vector3d p_WG(0.0, 0.0, 1.0);
  s.p_WB = Eigen::Vector3d(0.0, 0.0, 2.0);  // |p| = 1
  s.v_WB_W = Eigen::Vector3d(1.0, 0.0, 0.4);
  // d_obst exactly at the margin d_eps = 1 m: max(0, 1 - 1) = 0, no depth penalty.
  const RewardTerms t = compute_reward(s, p_WG, 1.0, 0.85, false, RewardParams{});

  EXPECT_NEAR(t.r_pos, 1.0, kRewardTol);               // 2 / (1 + 1)
  const double r_vel = 1.0 / (1.0 + std::sqrt(1.16));  // |v| = sqrt(1 + 0.16)
  EXPECT_NEAR(t.r_vel, r_vel, kRewardTol);
  EXPECT_NEAR(t.r_up, 0.2, kRewardTol);      // 1 / (1 + (1 - (-1))^2)
  EXPECT_NEAR(t.r_spin, 1.0, kRewardTol);    // r = 0
  EXPECT_NEAR(t.p_vel, -0.026, kRewardTol);  // -0.1 * 0.4^2 + (-0.01) * (-1)^2
  EXPECT_EQ(t.p_depth, 0.0);
  EXPECT_EQ(t.p_collision, 0.0);
  // 1 + 1 (r_vel + 0.2 + 1) - 0.026 = 2.65618 for r_vel = 0.481816.
  EXPECT_NEAR(t.total, 1.0 + (r_vel + 1.2) - 0.026, kRewardTol);
}

TEST(Reward, EveryTermCollisionByContactWhileRolledSideways) {
  // Rolled 90 deg about x: the body z axis lies horizontal, z_W(B) = cos(90 deg) = 0.
  BodyState s;
  s.q_WB = about(Eigen::Vector3d::UnitX(), kPi / 2);
  const Eigen::Vector3d p_WG(0.0, 0.0, 0.0);
  s.p_WB = Eigen::Vector3d(2.0, 3.0, 6.0);  // |p| = sqrt(4 + 9 + 36) = 7
  // Nothing in view (max range), but the force sensor fired: eq. 5.7's second case.
  const RewardTerms t = compute_reward(s, p_WG, 10.0, 10.0, true, RewardParams{});

  EXPECT_NEAR(t.r_pos, 0.25, kRewardTol);  // 2 / (1 + 7)
  EXPECT_NEAR(t.r_vel, 1.0, kRewardTol);   // still
  EXPECT_NEAR(t.r_up, 0.5, kRewardTol);    // 1 / (1 + (1 - 0)^2)
  EXPECT_NEAR(t.r_spin, 1.0, kRewardTol);
  EXPECT_EQ(t.p_vel, 0.0);
  EXPECT_EQ(t.p_depth, 0.0);
  EXPECT_EQ(t.p_collision, -2.0);
  // 0.25 + 0.25 (1 + 0.5 + 1) - 2 = 0.25 + 0.625 - 2.
  EXPECT_NEAR(t.total, -1.125, kRewardTol);
}

TEST(Reward, CollisionWhenTheBodyClearanceIsAtOrBelow20cm) {
  // Eq. 5.7 on the clearance of the collision body's surface; P_depth (eq. 5.6) stays on
  // d_obst, the distance from the camera (here 0.35 m: the point is 0.15 m beyond the front
  // face of a body whose camera sits 0.15 m behind it).
  const BodyState s = hovering_at(Eigen::Vector3d::Zero());
  const RewardTerms at =
      compute_reward(s, Eigen::Vector3d::Zero(), 0.35, 0.2, false, RewardParams{});
  EXPECT_EQ(at.p_collision, -2.0);                // clearance <= d_collision, eq. 5.7
  EXPECT_NEAR(at.p_depth, -0.04225, kRewardTol);  // -0.1 * (1 - 0.35)^2
  EXPECT_NEAR(at.total, 8.0 - 2.04225, kRewardTol);
  const RewardTerms beyond =
      compute_reward(s, Eigen::Vector3d::Zero(), 0.35, 0.21, false, RewardParams{});
  EXPECT_EQ(beyond.p_collision, 0.0);
  EXPECT_NEAR(beyond.p_depth, -0.04225, kRewardTol);
}

TEST(Reward, APointBesideTheRotorsCollidesThoughFarFromTheCamera) {
  // 0.3 m from the camera (beyond the thesis' 0.2 m from the camera) but 0.1 m from a rotor
  // guard: the margin is a clearance of the airframe, so this is a collision.
  const BodyState s = hovering_at(Eigen::Vector3d::Zero());
  EXPECT_TRUE(is_collision(false, 0.1, RewardParams{}));
  EXPECT_EQ(compute_reward(s, Eigen::Vector3d::Zero(), 0.3, 0.1, false, RewardParams{}).p_collision,
            -2.0);
  EXPECT_FALSE(is_collision(false, 0.3, RewardParams{}));
  EXPECT_TRUE(is_collision(true, 10.0, RewardParams{}));  // contact alone
}

TEST(Reward, CollisionPenaltyCountsOnceWhenContactAndNear) {
  const BodyState s = hovering_at(Eigen::Vector3d::Zero());
  const RewardTerms t = compute_reward(s, Eigen::Vector3d::Zero(), 0.1, 0.0, true, RewardParams{});
  EXPECT_EQ(t.p_collision, -2.0);
}

TEST(Reward, ForwardAndSidewaysFlightAreNotPenalised) {
  // P_vel penalises only the blind directions: vertical and backward (eq. 5.5).
  BodyState s = hovering_at(Eigen::Vector3d::Zero());
  s.v_WB_W = Eigen::Vector3d(1.5, -0.7, 0.0);
  const RewardTerms t =
      compute_reward(s, Eigen::Vector3d::Zero(), 10.0, 10.0, false, RewardParams{});
  EXPECT_EQ(t.p_vel, 0.0);
}

TEST(Reward, MaximumFollowsTheGains) {
  RewardParams p;
  p.k_pos = 3.0;
  p.k_vel = 0.5;
  p.k_up = 2.0;
  p.k_spin = 0.25;
  // K_pos + K_pos (K_vel + K_up + K_spin) = 3 + 3 * 2.75.
  const RewardTerms t = compute_reward(hovering_at(Eigen::Vector3d::Zero()),
                                       Eigen::Vector3d::Zero(), 10.0, 10.0, false, p);
  EXPECT_EQ(t.total, 11.25);
}

// ---------------------------------------------------------------------------------------------
// Observation (thesis eq. 4.2/4.3)

TEST(StateObservation, YawedBodyWithGoalAheadSeesGoalAlongItsX) {
  // Yaw +90 deg: x_B = +y_W and y_B = -x_W, so R_WB^T (x, y, z)_W = (y, -x, z)_B.
  BodyState s;
  s.q_WB = yaw_rotation(kPi / 2);
  s.p_WB = Eigen::Vector3d(0.0, 0.0, 1.0);
  const Eigen::Vector3d p_WG(0.0, 4.0, 1.0);  // 4 m ahead of the nose
  // Towards the goal at 1 m/s, drifting to world -x (= body left) and climbing.
  s.v_WB_W = Eigen::Vector3d(-0.3, 1.0, 0.5);
  s.w_WB_B = Eigen::Vector3d(0.1, -0.2, 0.3);
  const auto obs = build_state_observation(s, p_WG, 1.0);

  // p_WB - p_WG = (0, -4, 0)_W -> (-4, 0, 0)_B: the body sits 4 m behind the goal.
  EXPECT_NEAR(obs[0], -4.0f, kObsTol);
  EXPECT_NEAR(obs[1], 0.0f, kObsTol);
  EXPECT_NEAR(obs[2], 0.0f, kObsTol);
  // (-0.3, 1, 0.5)_W -> (1, 0.3, 0.5)_B.
  EXPECT_NEAR(obs[3], 1.0f, kObsTol);
  EXPECT_NEAR(obs[4], 0.3f, kObsTol);
  EXPECT_NEAR(obs[5], 0.5f, kObsTol);
  // q_WB = (cos 45 deg, 0, 0, sin 45 deg).
  EXPECT_NEAR(obs[6], std::sqrt(0.5f), kObsTol);
  EXPECT_NEAR(obs[7], 0.0f, kObsTol);
  EXPECT_NEAR(obs[8], 0.0f, kObsTol);
  EXPECT_NEAR(obs[9], std::sqrt(0.5f), kObsTol);
  // Body rates are already in B.
  EXPECT_FLOAT_EQ(obs[10], 0.1f);
  EXPECT_FLOAT_EQ(obs[11], -0.2f);
  EXPECT_FLOAT_EQ(obs[12], 0.3f);
}

TEST(StateObservation, QuaternionSignIsCanonicalWithNonNegativeW) {
  // -q is the same rotation as q; the observation must not depend on which one physics hands
  // over.
  BodyState pos;
  pos.q_WB = Eigen::Quaterniond(0.8, 0.0, 0.36, 0.48);  // |q| = sqrt(0.64+0.1296+0.2304) = 1
  pos.p_WB = Eigen::Vector3d(1.0, 2.0, 3.0);
  pos.v_WB_W = Eigen::Vector3d(0.4, -0.5, 0.6);
  BodyState neg = pos;
  neg.q_WB.coeffs() = -pos.q_WB.coeffs();
  const Eigen::Vector3d p_WG(-1.0, 0.5, 1.0);
  const auto a = build_state_observation(pos, p_WG, 1.0);
  const auto b = build_state_observation(neg, p_WG, 1.0);
  EXPECT_NEAR(b[6], 0.8f, kObsTol);
  EXPECT_NEAR(b[7], 0.0f, kObsTol);
  EXPECT_NEAR(b[8], 0.36f, kObsTol);
  EXPECT_NEAR(b[9], 0.48f, kObsTol);
  for (int i = 0; i < kStateDim; ++i) EXPECT_NEAR(a[i], b[i], kObsTol) << "index " << i;
}

// The sign table of the mirror image (ppo.mirror_coef) against the reflection done on the
// body state itself: p -> M p, v -> M v, R -> M R M, body rates -> (det M) M w, goal -> M g.
TEST(StateObservation, MirroringTheStateIsTheObservationOfTheReflectedBody) {
  const Eigen::Matrix3d M = Eigen::Vector3d(1, -1, 1).asDiagonal();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int k = 0; k < 20; ++k) {
    BodyState s;
    s.p_WB = {u(rng), u(rng), 1 + 0.5 * u(rng)};
    s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(u(rng), Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(0.2 * u(rng), Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(0.2 * u(rng), Eigen::Vector3d::UnitX()));
    s.v_WB_W = {u(rng), u(rng), u(rng)};
    s.w_WB_B = {u(rng), u(rng), u(rng)};
    const Eigen::Vector3d p_WG(u(rng), u(rng), 1.5);
    BodyState r;
    r.p_WB = M * s.p_WB;
    r.q_WB = Eigen::Quaterniond(Eigen::Matrix3d(M * s.q_WB.toRotationMatrix() * M));
    r.v_WB_W = M * s.v_WB_W;
    r.w_WB_B = -(M * s.w_WB_B);  // det M = -1
    const auto obs = build_state_observation(s, p_WG, 1.25);
    const auto reflected = build_state_observation(r, M * p_WG, 1.25);
    std::array<float, kStateDim> mirrored{};
    mirror_states(obs.data(), 1, mirrored.data());
    for (int i = 0; i < kStateDim; ++i) {
      EXPECT_NEAR(mirrored[i], reflected[i], 1e-5f) << "draw " << k << ", index " << i;
    }
    std::array<float, kStateDim> back{};
    mirror_states(mirrored.data(), 1, back.data());
    EXPECT_EQ(back, obs);  // an involution
  }
}

TEST(StateObservation, PositionScaleDividesPositionOnly) {
  // A 30 m world normalised to the 16 m one: scale = 30 / 16 = 1.875.
  BodyState s;
  s.p_WB = Eigen::Vector3d(3.0, -1.5, 1.75);
  s.v_WB_W = Eigen::Vector3d(1.0, 0.0, -0.5);
  const Eigen::Vector3d p_WG(0.0, 0.0, 1.0);
  const auto obs = build_state_observation(s, p_WG, 30.0 / 16.0);
  // (3, -1.5, 0.75) / 1.875 = (1.6, -0.8, 0.4); velocities untouched.
  EXPECT_NEAR(obs[0], 1.6f, kObsTol);
  EXPECT_NEAR(obs[1], -0.8f, kObsTol);
  EXPECT_NEAR(obs[2], 0.4f, kObsTol);
  EXPECT_NEAR(obs[3], 1.0f, kObsTol);
  EXPECT_NEAR(obs[4], 0.0f, kObsTol);
  EXPECT_NEAR(obs[5], -0.5f, kObsTol);
  EXPECT_EQ(obs[6], 1.0f);  // identity attitude
}

// ---------------------------------------------------------------------------------------------
// Camera model and d_obst (thesis §5.1.1)

// An odd-sized camera has a pixel whose centre lies on the optical axis.
CameraModel odd_camera() {
  CameraModel cam;
  cam.width = 129;
  cam.height = 73;
  return cam;
}

std::vector<float> empty_image(const CameraModel& cam) {
  return std::vector<float>(static_cast<std::size_t>(cam.width) * cam.height, 1.0f);
}

float& pixel(std::vector<float>& img, const CameraModel& cam, int row, int col) {
  return img[static_cast<std::size_t>(row) * cam.width + col];
}

TEST(CameraModel, FocalLengthFromHorizontalFov) {
  CameraModel cam;
  cam.hfov_rad = kPi / 2;  // tan(45 deg) = 1, so f = width / 2
  EXPECT_NEAR(cam.focal_px(), 64.0, 1e-12);
  cam.hfov_rad = 1.5;  // 64 / tan(0.75) = 68.70 px
  EXPECT_NEAR(cam.focal_px(), 64.0 / std::tan(0.75), 1e-12);
}

TEST(CameraModel, CentrePixelOfOddImageLooksAlongOpticalAxis) {
  const CameraModel cam = odd_camera();
  const Eigen::Vector3d ray = cam.ray_C(36, 64);  // centre (64.5, 36.5) = (129/2, 73/2)
  EXPECT_NEAR(ray.x(), 1.0, 1e-15);
  EXPECT_NEAR(ray.y(), 0.0, 1e-15);
  EXPECT_NEAR(ray.z(), 0.0, 1e-15);
}

TEST(CameraModel, CentreIshPixelsOfEvenImageStraddleTheAxis) {
  // 128 x 72: the four pixels around the principal point (64, 36) have centres half a pixel
  // off in each direction: (f, +-0.5, +-0.5) / sqrt(f^2 + 0.5).
  const CameraModel cam;
  const double f = cam.focal_px();
  const double n = std::sqrt(f * f + 0.5);
  const Eigen::Vector3d up_left = cam.ray_C(35, 63);
  EXPECT_NEAR(up_left.x(), f / n, 1e-15);
  EXPECT_NEAR(up_left.y(), 0.5 / n, 1e-15);  // col < width/2 is left, +y_C
  EXPECT_NEAR(up_left.z(), 0.5 / n, 1e-15);  // row < height/2 is up, +z_C
  const Eigen::Vector3d down_right = cam.ray_C(36, 64);
  EXPECT_NEAR(down_right.x(), f / n, 1e-15);
  EXPECT_NEAR(down_right.y(), -0.5 / n, 1e-15);
  EXPECT_NEAR(down_right.z(), -0.5 / n, 1e-15);
}

TEST(CameraModel, LeftEdgeOfFirstColumnIsAtHalfTheHorizontalFov) {
  // The azimuth of a ray is atan(dx / f) whatever its row. Column 0's centre is at
  // dx = width/2 - 0.5, so adding back the half pixel gives its left edge at dx = width/2,
  // whose azimuth must be hfov/2. Checked for the default and the thesis' 480 x 270 preset.
  for (const CameraModel cam : {CameraModel{}, CameraModel{480, 270, 1.5, 0.2, 10.0}}) {
    const double f = cam.focal_px();
    for (int row : {0, cam.height / 2, cam.height - 1}) {
      const Eigen::Vector3d left = cam.ray_C(row, 0);
      const double dx_centre = f * left.y() / left.x();
      EXPECT_NEAR(dx_centre, 0.5 * cam.width - 0.5, 1e-9);
      EXPECT_NEAR(std::atan((dx_centre + 0.5) / f), 0.5 * cam.hfov_rad, 1e-12);
      // The last column mirrors the first.
      const Eigen::Vector3d right = cam.ray_C(row, cam.width - 1);
      EXPECT_NEAR(right.y(), -left.y(), 1e-15);
      EXPECT_NEAR(right.z(), left.z(), 1e-15);
    }
  }
}

TEST(CameraModel, RaysAreUnitVectors) {
  const CameraModel cam;
  for (int row : {0, 17, 71}) {
    for (int col : {0, 40, 127}) EXPECT_NEAR(cam.ray_C(row, col).norm(), 1.0, 1e-15);
  }
}

TEST(MinObstacleDistance, EmptyImageReadsMaxRange) {
  const CameraModel cam;
  const std::vector<float> img = empty_image(cam);
  EXPECT_EQ(min_obstacle_distance(img.data(), cam), 10.0);
}

TEST(MinObstacleDistance, OnAxisPixelReadsItsZDepth) {
  // On the axis range = z = 0.3 * 10 m. 0.3f is 0.30000001 in float, hence 1e-6.
  const CameraModel cam = odd_camera();
  std::vector<float> img = empty_image(cam);
  pixel(img, cam, 36, 64) = 0.3f;
  EXPECT_NEAR(min_obstacle_distance(img.data(), cam), 3.0, 1e-6);
}

TEST(MinObstacleDistance, CornerPixelReadsZOverCosine) {
  // Corner (0, 0) of 128 x 72: dx = 63.5, dy = 35.5 px off the principal point, so
  // 1/cos = sqrt(f^2 + 63.5^2 + 35.5^2) / f = 100.06 / 68.70 = 1.4565 and z = 0.25 * 10 m
  // (0.25 is exact in float), range = 3.641 m.
  const CameraModel cam;
  std::vector<float> img = empty_image(cam);
  pixel(img, cam, 0, 0) = 0.25f;
  const double f = 64.0 / std::tan(0.75);
  const double expected = 2.5 * std::sqrt(f * f + 63.5 * 63.5 + 35.5 * 35.5) / f;
  EXPECT_NEAR(min_obstacle_distance(img.data(), cam), expected, 1e-12);
  // The same number is the norm of the back-projected point z ray / ray.x.
  EXPECT_NEAR(expected, (2.5 * cam.ray_C(0, 0) / cam.ray_C(0, 0).x()).norm(), 1e-12);
}

TEST(MinObstacleDistance, ZeroPixelReadsMinRange) {
  const CameraModel cam;
  std::vector<float> img = empty_image(cam);
  pixel(img, cam, 10, 20) = 0.5f;   // 5 m or more
  pixel(img, cam, 40, 100) = 0.0f;  // nearer than the 0.2 m min range
  EXPECT_EQ(min_obstacle_distance(img.data(), cam), 0.2);
}

TEST(MinObstacleDistance, MinimumIsEuclideanNotZDepth) {
  // Odd camera, f = 64.5 / tan(0.75) = 69.24 px. The corner pixel's z = 1.6 m is smaller than
  // the centre's 2.0 m, but its range 1.6 sqrt(f^2 + 64^2 + 36^2) / f = 1.6 * 1.4577 = 2.33 m
  // is larger, so the centre wins.
  const CameraModel cam = odd_camera();
  std::vector<float> img = empty_image(cam);
  pixel(img, cam, 36, 64) = 0.2f;
  pixel(img, cam, 0, 0) = 0.16f;
  EXPECT_NEAR(min_obstacle_distance(img.data(), cam), 2.0, 1e-6);
}

TEST(MinObstacleDistance, NoisyValuesOutsideTheRangeAreClassified) {
  // Additive depth noise (DESIGN.md §4) can push a no-return pixel above 1 and a near one
  // below 0; NaN carries no data.
  const CameraModel cam;
  std::vector<float> img = empty_image(cam);
  pixel(img, cam, 5, 5) = 1.04f;
  pixel(img, cam, 6, 6) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(min_obstacle_distance(img.data(), cam), 10.0);
  pixel(img, cam, 7, 7) = -0.03f;
  EXPECT_EQ(min_obstacle_distance(img.data(), cam), 0.2);
}

TEST(MinObstacleDistance, MatchesBruteForcePointCloudOnThesisResolution) {
  // Reference: back-project every pixel to the point z ray / ray.x and take the smallest norm,
  // the thesis' own description. Values in (0.05, 1) with ~30% no-return pixels.
  const CameraModel cam{480, 270, 1.5, 0.2, 10.0};
  std::mt19937_64 rng(20240501);
  std::uniform_real_distribution<float> value(0.05f, 1.0f);
  std::bernoulli_distribution no_return(0.3);
  std::vector<float> img = empty_image(cam);
  double reference = cam.max_range_m;
  for (int row = 0; row < cam.height; ++row) {
    for (int col = 0; col < cam.width; ++col) {
      if (no_return(rng)) continue;
      const float d = value(rng);
      pixel(img, cam, row, col) = d;
      const Eigen::Vector3d ray = cam.ray_C(row, col);
      reference = std::min(reference, (d * cam.max_range_m * ray / ray.x()).norm());
    }
  }
  EXPECT_NEAR(min_obstacle_distance(img.data(), cam), reference, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Clearance of the collision body (the depth rule of eq. 5.7, measured from the body)

// The default body 0.50 x 0.50 x 0.15 m and the default mount p_BC = (0.10, 0, 0.03), level.
const Eigen::Vector3d kP_BC(0.10, 0.0, 0.03);

TEST(MinBodyClearance, EmptyImageReadsMaxRange) {
  const CameraModel cam;
  const std::vector<float> img = empty_image(cam);
  EXPECT_EQ(
      min_body_clearance(img.data(), cam, kP_BC, Eigen::Matrix3d::Identity(), CollisionBody{}),
      10.0);
}

TEST(MinBodyClearance, OnAxisPointIsMeasuredFromTheFrontFace) {
  // z = 1 m straight ahead of the camera: p_B = (1.10, 0, 0.03), inside the body's y and z
  // extent, so the clearance is 1.10 - 0.25 (half the length) = 0.85 m; d_obst reads 1.0 m.
  const CameraModel cam = odd_camera();
  std::vector<float> img = empty_image(cam);
  pixel(img, cam, 36, 64) = 0.1f;
  const double c =
      min_body_clearance(img.data(), cam, kP_BC, Eigen::Matrix3d::Identity(), CollisionBody{});
  EXPECT_NEAR(c, 0.85, 1e-6);  // 0.1f = 0.1 + 1.5e-9
  EXPECT_NEAR(min_obstacle_distance(img.data(), cam), 1.0, 1e-6);
}

TEST(MinBodyClearance, PointBesideTheRotorsIsNearTheBodyThoughFarFromTheCamera) {
  // The left edge column of the odd camera looks 0.744 rad off the axis. At z = 0.22 m the
  // point is p_C = (0.22, 0.22 * 64 / f, 0) with f = 64.5 / tan(0.75) = 69.24 px:
  // (0.22, 0.2034, 0); in B (0.32, 0.2034, 0.03), just beyond the front face (x 0.25) and
  // inside the width, so the clearance is 0.07 m while d_obst is |p_C| = 0.2996 m.
  const CameraModel cam = odd_camera();
  std::vector<float> img = empty_image(cam);
  pixel(img, cam, 36, 0) = 0.022f;
  const double f = 64.5 / std::tan(0.75);
  const Eigen::Vector3d p_C(0.22, 0.22 * 64.0 / f, 0.0);
  const double c =
      min_body_clearance(img.data(), cam, kP_BC, Eigen::Matrix3d::Identity(), CollisionBody{});
  EXPECT_NEAR(c, 0.10 + 0.22 - 0.25, 1e-6);
  EXPECT_NEAR(min_obstacle_distance(img.data(), cam), p_C.norm(), 1e-6);
  EXPECT_GT(min_obstacle_distance(img.data(), cam), 0.2);  // the thesis' camera rule misses it
}

TEST(MinBodyClearance, ZeroPixelCountsAsTouching) {
  const CameraModel cam;
  std::vector<float> img = empty_image(cam);
  pixel(img, cam, 10, 20) = 0.5f;
  pixel(img, cam, 40, 100) = 0.0f;
  EXPECT_EQ(
      min_body_clearance(img.data(), cam, kP_BC, Eigen::Matrix3d::Identity(), CollisionBody{}),
      0.0);
}

TEST(MinBodyClearance, MatchesBruteForceForAPitchedMountAndAnOddBody) {
  // Reference without the pruning: every pixel back-projected, rotated by R_BC (pitch 0.3 rad
  // down), shifted by p_BC and measured to the box by clamping. Values in (0.005, 0.2), i.e.
  // 5 cm to 2 m, so that many points lie near the body, with ~50% no-return pixels.
  const CameraModel cam{160, 90, 1.5, 0.2, 10.0};
  const CollisionBody body{0.6, 0.4, 0.2};
  const Eigen::Matrix3d R_BC = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d p_BC(0.2, 0.05, -0.02);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> value(0.005f, 0.2f);
  std::bernoulli_distribution no_return(0.5);
  std::vector<float> img = empty_image(cam);
  double reference = cam.max_range_m;
  const Eigen::Vector3d h(0.3, 0.2, 0.1);
  for (int row = 0; row < cam.height; ++row) {
    for (int col = 0; col < cam.width; ++col) {
      if (no_return(rng)) continue;
      const float d = value(rng);
      pixel(img, cam, row, col) = d;
      const Eigen::Vector3d ray = cam.ray_C(row, col);
      const Eigen::Vector3d p_B = p_BC + R_BC * (d * cam.max_range_m * ray / ray.x());
      const Eigen::Vector3d nearest = p_B.cwiseMax(-h).cwiseMin(h);
      reference = std::min(reference, (p_B - nearest).norm());
    }
  }
  EXPECT_LT(reference, 0.3);  // the case exercises points near the body
  EXPECT_NEAR(min_body_clearance(img.data(), cam, p_BC, R_BC, body), reference, 1e-9);
}

// The AVX-512 row loops (task.cpp) against the portable ones, bit for bit: widths that leave
// row tails of 0 to 15 pixels, images mixing near and far returns, and in half of the trials
// the values the loops must classify (exactly 0 and 1, below 0 and above 1 from noise, NaN).
// Near returns lie 0.5-1.5 m ahead, outside the body (the camera's reach to its far corner is
// ~0.4 m), so that clearances come from measured points; a 0 pixel gives the touching 0.
TEST(PixelLoops, Avx512GivesThePortableLoopsBits) {
  if (!__builtin_cpu_supports("avx512f")) GTEST_SKIP() << "this CPU has no AVX-512F";
  const std::vector<float> specials = {0.0f, 1.0f, -0.02f, 1.03f,
                                       std::numeric_limits<float>::quiet_NaN()};
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<float> value(0.0f, 1.0f);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int cases = 0, touching = 0, measured = 0;
  for (auto [h, w] : {std::pair{72, 128}, std::pair{270, 480}, std::pair{9, 37}, std::pair{4, 1},
                      std::pair{3, 17}, std::pair{5, 15}, std::pair{6, 2}, std::pair{4, 7},
                      std::pair{3, 14}, std::pair{2, 29}, std::pair{3, 43}, std::pair{2, 60}}) {
    const CameraModel cam{w, h, 1.5, 0.2, 10.0};
    for (int trial = 0; trial < 8; ++trial) {
      // Trials 0-3 have no special values; 4-7 have 1-4 % of them.
      const double p_special = trial < 4 ? 0.0 : 0.01 * (trial - 3);
      std::bernoulli_distribution special(p_special), far(0.6);
      std::vector<float> img = empty_image(cam);
      for (float& v : img) {
        if (special(rng)) {
          v = specials[rng() % specials.size()];
        } else {
          v = far(rng) ? 0.5f + 0.5f * value(rng) : 0.05f + 0.1f * value(rng);
        }
      }
      const Eigen::Matrix3d R_BC =
          Eigen::AngleAxisd(0.4 * unit(rng), Eigen::Vector3d::UnitY()).toRotationMatrix();
      const Eigen::Vector3d p_BC(0.1 + 0.1 * unit(rng), 0.05 * unit(rng), 0.03 * unit(rng));
      const CollisionBody body{0.5, 0.5, 0.15};
      const double d_fast = min_obstacle_distance(img.data(), cam, PixelLoop::kFastest);
      const double d_portable = min_obstacle_distance(img.data(), cam, PixelLoop::kPortable);
      EXPECT_EQ(d_fast, d_portable) << w << "x" << h << " trial " << trial;
      const double c_fast =
          min_body_clearance(img.data(), cam, p_BC, R_BC, body, PixelLoop::kFastest);
      const double c_portable =
          min_body_clearance(img.data(), cam, p_BC, R_BC, body, PixelLoop::kPortable);
      EXPECT_EQ(c_fast, c_portable) << w << "x" << h << " trial " << trial;
      ++cases;
      touching += c_portable == 0.0;
      measured += c_portable > 0.0 && c_portable < cam.max_range_m;
    }
  }
  // Both kinds of result were compared, measured clearances in most cases (every trial
  // without special values gives one).
  EXPECT_GT(touching, 0);
  EXPECT_GE(measured, cases / 2);
}

// ---------------------------------------------------------------------------------------------
// Bounds and episode end

TEST(OutOfBounds, InsideAndOnTheBoundaryAreIn) {
  const Bounds b;  // |x| <= 8, |y| <= 4, z in [0, 3]
  EXPECT_FALSE(out_of_bounds(Eigen::Vector3d(0.0, 0.0, 1.5), b));
  EXPECT_FALSE(out_of_bounds(Eigen::Vector3d(8.0, -4.0, 0.0), b));
  EXPECT_FALSE(out_of_bounds(Eigen::Vector3d(-8.0, 4.0, 3.0), b));
}

TEST(OutOfBounds, EachFaceJustBeyondIsOut) {
  const Bounds b;
  EXPECT_TRUE(out_of_bounds(Eigen::Vector3d(8.01, 0.0, 1.0), b));
  EXPECT_TRUE(out_of_bounds(Eigen::Vector3d(-8.01, 0.0, 1.0), b));
  EXPECT_TRUE(out_of_bounds(Eigen::Vector3d(0.0, 4.01, 1.0), b));
  EXPECT_TRUE(out_of_bounds(Eigen::Vector3d(0.0, -4.01, 1.0), b));
  EXPECT_TRUE(out_of_bounds(Eigen::Vector3d(0.0, 0.0, -0.01), b));
  EXPECT_TRUE(out_of_bounds(Eigen::Vector3d(0.0, 0.0, 3.01), b));
}

TEST(OutOfBounds, NonFinitePositionIsOut) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(out_of_bounds(Eigen::Vector3d(nan, 0.0, 1.0), Bounds{}));
  EXPECT_TRUE(out_of_bounds(Eigen::Vector3d(0.0, 0.0, nan), Bounds{}));
}

TEST(EpisodeEnd, EveryCombinationOfCollisionOutOfBoundsAndTimeout) {
  struct Case {
    bool collision, oob, timeout;
    Outcome outcome;
    bool terminated, truncated;
  };
  // Collision beats out-of-bounds beats timeout; only a timeout alone is a truncation.
  const Case cases[] = {
      {false, false, false, Outcome::kNone, false, false},
      {false, false, true, Outcome::kTimeout, false, true},
      {false, true, false, Outcome::kOutOfBounds, true, false},
      {false, true, true, Outcome::kOutOfBounds, true, false},
      {true, false, false, Outcome::kCollision, true, false},
      {true, false, true, Outcome::kCollision, true, false},
      {true, true, false, Outcome::kCollision, true, false},
      {true, true, true, Outcome::kCollision, true, false},
  };
  constexpr int kMaxSteps = 100;
  for (const Case& c : cases) {
    const int step = c.timeout ? kMaxSteps : kMaxSteps / 2;
    const EpisodeEnd e = check_episode_end(c.collision, c.oob, step, kMaxSteps);
    SCOPED_TRACE(::testing::Message()
                 << "collision=" << c.collision << " oob=" << c.oob << " timeout=" << c.timeout);
    EXPECT_EQ(e.outcome, c.outcome);
    EXPECT_EQ(e.terminated, c.terminated);
    EXPECT_EQ(e.truncated, c.truncated);
  }
}

TEST(EpisodeEnd, OnlyAnOutOfBoundsEndAddsItsPenalty) {
  RewardParams p;
  p.k_out_of_bounds = -3.0;
  for (const Outcome o :
       {Outcome::kNone, Outcome::kTimeout, Outcome::kCollision, Outcome::kOutOfBounds}) {
    RewardTerms t;
    t.total = 0.5;
    EpisodeEnd e;
    e.outcome = o;
    add_end_penalty(e, p, &t);
    const bool oob = o == Outcome::kOutOfBounds;
    EXPECT_EQ(t.p_bounds, oob ? -3.0 : 0.0);
    EXPECT_EQ(t.total, oob ? -2.5 : 0.5);
  }
  EXPECT_EQ(RewardParams{}.k_out_of_bounds, RewardParams{}.k_collision);  // the default
}

TEST(EpisodeEnd, TimeoutAfterTheLastAllowedStep) {
  // `step` counts steps taken: with T = 100, step 100 is the last one.
  EXPECT_EQ(check_episode_end(false, false, 99, 100).outcome, Outcome::kNone);
  EXPECT_EQ(check_episode_end(false, false, 100, 100).outcome, Outcome::kTimeout);
  EXPECT_EQ(check_episode_end(false, false, 101, 100).outcome, Outcome::kTimeout);
}

// ---------------------------------------------------------------------------------------------
// Action scaling (DESIGN.md §4)

TEST(ScaleAction, ClipsToUnitBoxThenScales) {
  // Defaults u_max = 1 m/s, w_max = 1 m/s, r_max = 1 rad/s (the thesis' clipped actions).
  const float a[3] = {0.5f, -2.0f, 3.0f};
  const VelocityCommand c = scale_action(a, ActionScale{});
  EXPECT_DOUBLE_EQ(c.u_mps, 0.5);
  EXPECT_DOUBLE_EQ(c.w_mps, -1.0);
  EXPECT_DOUBLE_EQ(c.r_radps, 1.0);
}

TEST(ScaleAction, UsesEachAxisOwnScale) {
  const float a[3] = {1.0f, 1.0f, -1.0f};
  const VelocityCommand c = scale_action(a, ActionScale{2.0, 0.5, 0.8});
  EXPECT_DOUBLE_EQ(c.u_mps, 2.0);
  EXPECT_DOUBLE_EQ(c.w_mps, 0.5);
  EXPECT_DOUBLE_EQ(c.r_radps, -0.8);
}

TEST(ScaleAction, NanBecomesZeroAndInfinityClips) {
  const float inf = std::numeric_limits<float>::infinity();
  const float a[3] = {std::numeric_limits<float>::quiet_NaN(), -inf, inf};
  const VelocityCommand c = scale_action(a, ActionScale{});
  EXPECT_EQ(c.u_mps, 0.0);
  EXPECT_DOUBLE_EQ(c.w_mps, -1.0);
  EXPECT_DOUBLE_EQ(c.r_radps, 1.0);
}

}  // namespace
}  // namespace navrl::sim
