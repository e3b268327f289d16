#pragma once
// Policy evaluation (thesis §7.2): a policy from a learner checkpoint flown deterministically
// (policy mean, mu latent) for N episodes on a layout, with the noise models of §7.2.2-7.2.3.
// Episode i draws everything random (spawn/goal jitter, noise) from its own seed, so results
// do not depend on how episodes are split over processes.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "config/config.h"
#include "nets/encoder_inference.h"
#include "sim/task.h"

namespace navrl::actors {

// What a learner checkpoint (checkpoints/latest.ckpt) holds for acting.
struct EvalPolicy {
  std::string path;
  Config config;                        // the run's configuration
  std::vector<std::uint8_t> policy;     // POLICY blob (actor-critic + normalisers)
  std::vector<std::uint8_t> vae_model;  // VAE parameters (encoder + decoder)
  std::vector<std::uint8_t> encoder;    // ENCODER blob
};

// Throws std::runtime_error naming the file and what is wrong (missing, not a checkpoint,
// corrupt, wrong architecture).
EvalPolicy load_eval_policy(const std::string& checkpoint_path);

struct EpisodeResult {
  int index = 0;
  sim::Outcome outcome = sim::Outcome::kNone;
  int length_steps = 0;
  double episode_return = 0;
  double final_goal_distance_m = 0;
  bool goal_reached = false;
  double time_to_goal_s = -1;  // first time within 1 m of the goal (-1: never)
  double path_length_m = 0;
  Eigen::Vector3d p_WG = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3f> trajectory_W;
  double act_ms = 0;  // the controller's compute time for this episode (its share of batches)
  // Collisions only: how the last step met the obstacle, and what it was.
  //   collision_seen  seen points came within d_collision of the body (sim::is_collision):
  //                   the obstacle was in the depth image. false: a contact with nothing that
  //                   close in the image, so what the body touched was outside the camera's
  //                   view (beside, behind, above or below it).
  //   collision_with  the surface nearest to the body's centre (sim::nearest_surface): an
  //                   asset name, "wall" or "ground"
  //   collision_bearing_rad  that surface point's direction from the body's centre, about z_B
  //                   from x_B, in (-pi, pi]: 0 straight ahead, +-pi/2 beside, +-pi behind
  //   collision_elevation_rad  and above the x_B-y_B plane, in [-pi/2, pi/2] (-pi/2: below)
  bool collision_seen = false;
  std::string collision_with;
  double collision_bearing_rad = 0;
  double collision_elevation_rad = 0;
};

// What a controller may know of each env besides its observation. A model-based planner
// keeps per-env memory and needs metres; the policy uses neither.
struct EnvView {
  int slot = 0;                // the env's place in the batch, stable through an episode
  bool episode_start = false;  // first step of a new episode in this slot
  double position_scale = 1;   // state[0:3) * position_scale = p_GB_B [m] (sim/task.h)
};

// Acts for a batch of envs: state [n][13], depth [n][H][W] -> actions [n][3].
class EvalController {
 public:
  virtual ~EvalController() = default;
  // Called before every act() with the same n envs in the same order.
  virtual void observe(const EnvView* /*views*/, int /*n*/) {}
  virtual void act(const float* state, const float* depth, int n, float* actions) = 0;
};

// The checkpoint's policy: fast encoder mu, then the policy mean.
// precision: the fast encoder's arithmetic (the machine's choice, not the checkpoint's).
// symmetric: act with the mean of the policy and its mirror image, (pi(o) + S pi(M o)) / 2
// (sim/observation_layout.h), so that the mirror image of a world is flown as the mirror image
// of its flight; twice the encoder and policy work.
std::unique_ptr<EvalController> make_policy_controller(
    const EvalPolicy& p, int height, int width,
    nets::EncoderPrecision precision = nets::EncoderPrecision::kFp32, bool symmetric = false);
// Flies straight at the goal (turns towards it, climbs/sinks to its height): a reference
// policy for tests and sanity checks.
std::unique_ptr<EvalController> make_straight_controller();

// Runs episodes [first, first + count) of the env configured by `sim` (a layout or level),
// `batch` envs at a time. Episode i is seeded with mix(seed, i).
std::vector<EpisodeResult> run_episodes(const SimConfig& sim, EvalController& controller, int first,
                                        int count, std::uint64_t seed, int batch = 16);

// One line per episode (text) and back: how worker processes hand results over.
std::string episode_to_line(const EpisodeResult& r);
EpisodeResult episode_from_line(const std::string& line);

}  // namespace navrl::actors
