#pragma once
// The navigation task as pure functions (STYLE.md §5): observation (thesis eq. 4.2/4.3),
// reward (thesis eq. 5.1-5.8, table 5.1, with DESIGN.md §5's R_up), d_obst and the body's
// clearance from depth, and termination. None of them needs a world, a renderer or DDS.

#include <array>
#include <cstdint>
#include <vector>

#include "sim/collision_body.h"
#include "sim/frames.h"
#include "sim/observation_layout.h"
#include "sim/outcome.h"

namespace navrl::sim {

// Observation state s_t (13 floats), goal frame G, thesis eq. 4.2/4.3:
//   [0:3)  p_GB_B  body position relative to the goal, expressed in B [m] (divided by
//                  `position_scale`, see below)
//   [3:6)  v_GB_B  linear velocity expressed in B [m/s]
//   [6:10) q_GB    orientation (w, x, y, z); G is parallel to W so q_GB = q_WB, sign chosen
//                  with w >= 0
//   [10:13) w_GB_B angular velocity expressed in B [rad/s]
// position_scale: 1 for the thesis; the environment length X [m] / 16 when the size
// normalisation (DESIGN.md §4, beyond thesis §9.2.3) is on, so that positions in a 30 m
// world look like those of the 16 m world the policy first learned in.
std::array<float, kStateDim> build_state_observation(const BodyState& s,
                                                     const Eigen::Vector3d& p_WG,
                                                     double position_scale);

// Reward parameters, thesis table 5.1.
struct RewardParams {
  double k_pos = 2.0;
  double k_vel = 1.0;
  double k_up = 1.0;
  double k_spin = 1.0;
  double k_collision = -2.0;
  // Not in the thesis (README "Simulation"): the step that ends out of bounds. With 0 a
  // policy about to collide learns to climb out of the top, which costs it nothing more.
  double k_out_of_bounds = -2.0;
  double alpha_vert = -0.1;
  double alpha_back = -0.01;
  double mu_dist = -0.1;
  double d_eps_m = 1.0;  // safety margin of P_depth [m], on d_obst (from the camera)
  // Collision margin [m] (thesis table 5.1's d_collision, §7.1: "an obstacle is < 0.2 m away
  // from it"): a step whose seen obstacle points come this close to the collision body's
  // surface is a collision (eq. 5.7). The thesis measured d_obst from the camera of a model
  // whose contact geometry was its own; here ODE's contact of the real airframe box is the
  // primary collision, and the margin is measured from that box's surface so that it means
  // the same clearance whatever the camera mount (measured from the camera, 0.15 m behind the
  // front face, it would be 5 cm of clearance ahead and none to the sides).
  double d_collision_m = 0.2;
};

// Every term of eq. 5.8 for one step, for the step info / metrics.
struct RewardTerms {
  double r_pos = 0;        // eq. 5.1: K_pos / (1 + |p|)
  double r_vel = 0;        // eq. 5.2: K_vel / (1 + |v|)
  double r_up = 0;         // DESIGN.md §5: K_up / (1 + (1 - z_W(B))^2), z_W(B) = world-z
                           //   component of the body z axis (1 upright, -1 upside down)
  double r_spin = 0;       // eq. 5.4: K_spin / (1 + r^2), r = yaw rate (body z rate)
  double p_vel = 0;        // eq. 5.5: alpha_vert w^2 + alpha_back min(u, 0)^2 (body frame)
  double p_depth = 0;      // eq. 5.6: mu_dist max(0, d_eps - d_obst)^2
  double p_collision = 0;  // eq. 5.7: K_collision if clearance <= d_collision or contact
  double p_bounds = 0;     // K_out_of_bounds if the step ended the episode out of bounds
  double total = 0;        // eq. 5.8: r_pos + r_pos (r_vel + r_up + r_spin) + penalties
};

// Eq. 5.7's collision: a contact of the body, or seen obstacle points within d_collision of
// the body's surface.
bool is_collision(bool contact, double clearance_m, const RewardParams& params);

// d_obst_m: distance from the camera to the nearest obstacle point it sees [m] (the camera's
// max range when nothing is seen), for P_depth; clearance_m: distance from the collision
// body's surface to the nearest seen point (min_body_clearance); contact: the physics
// reported a contact this step.
RewardTerms compute_reward(const BodyState& s, const Eigen::Vector3d& p_WG, double d_obst_m,
                           double clearance_m, bool contact, const RewardParams& params);

// Pinhole model of the depth camera (frames.h, frame C): focal length from the horizontal
// FOV, principal point at the image centre, square pixels.
struct CameraModel {
  int width = 128;
  int height = 72;
  double hfov_rad = 1.5;
  double min_range_m = 0.2;
  double max_range_m = 10.0;

  double focal_px() const;  // (width / 2) / tan(hfov / 2)
  // Unit direction in C of the ray through the centre of pixel (row, col).
  Eigen::Vector3d ray_C(int row, int col) const;
};

// How the per-pixel passes below loop: kFastest takes AVX-512 (16 pixels per step) where the CPU
// has it; kPortable always runs the plain loops. Both give bit-identical results (tested).
enum class PixelLoop { kFastest, kPortable };

// Nearest obstacle distance from a normalised depth image (row-major, height x width,
// value = z-depth along x_C / max_range, 1 = no return, 0 = nearer than min range): the
// minimum Euclidean norm of the back-projected point cloud (thesis §5.1.1). Pixels that
// read 1.0 are ignored; returns max_range_m if every pixel is empty. A 0 pixel counts as
// min_range_m.
double min_obstacle_distance(const float* depth, const CameraModel& cam,
                             PixelLoop loop = PixelLoop::kFastest);

// Nearest distance from the collision body's surface to the same point cloud [m]: every
// pixel back-projected into B through the camera pose (p_BC, R_BC) and measured to the body
// box (0 inside it). A 0 pixel (something nearer than the sensor's min range) counts as
// touching, 0; returns max_range_m if every pixel is empty.
double min_body_clearance(const float* depth, const CameraModel& cam, const Eigen::Vector3d& p_BC,
                          const Eigen::Matrix3d& R_BC, const CollisionBody& body,
                          PixelLoop loop = PixelLoop::kFastest);

struct Bounds {
  double x_half_m = 8.0;  // |x| <= X/2
  double y_half_m = 4.0;  // |y| <= Y/2
  double z_min_m = 0.0;
  double z_max_m = 3.0;
};

bool out_of_bounds(const Eigen::Vector3d& p_WB, const Bounds& b);

// Episode end after step `step` (1-based count of steps taken) of at most `max_steps`.
// Collision wins over out-of-bounds, which wins over timeout. Timeouts are truncations
// (the learner bootstraps the critic); collisions and out-of-bounds terminate.
struct EpisodeEnd {
  Outcome outcome = Outcome::kNone;
  bool terminated = false;
  bool truncated = false;
};
EpisodeEnd check_episode_end(bool collision, bool out_of_bounds, int step, int max_steps);
// Adds the out-of-bounds penalty to a step's reward when `end` is out of bounds (a collision,
// which takes precedence in check_episode_end, has its own in compute_reward).
void add_end_penalty(const EpisodeEnd& end, const RewardParams& params, RewardTerms* terms);

// The 3 actions in [-1, 1] (clipped here) scaled to commands (DESIGN.md §4). The limits are
// the thesis': it wrote the clipped actions straight into the root-state velocity and yaw
// rate (§6.2.1, "simply altering the quadrotor state ... to be the desired action velocity";
// §6.3.2, actions "clipped if their values exceed 1"), so |u|, |w| <= 1 m/s and |r| <= 1
// rad/s. sim.u_max_mps / w_max_mps / r_max_radps (config) default to the same values.
struct ActionScale {
  double u_max_mps = 1.0;    // body-x velocity
  double w_max_mps = 1.0;    // body-z velocity
  double r_max_radps = 1.0;  // yaw rate
};
struct VelocityCommand {
  double u_mps = 0;    // desired body-x velocity
  double w_mps = 0;    // desired body-z (vertical) velocity
  double r_radps = 0;  // desired yaw rate
};
VelocityCommand scale_action(const float* action3, const ActionScale& scale);

}  // namespace navrl::sim
