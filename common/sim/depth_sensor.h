#pragma once
// What the depth camera reports, as opposed to what it sees (sim/depth_camera.h renders the
// clean image): a noise model and a latency, applied to each frame after rendering. Reward,
// collision and the VAE's targets keep using the clean image; only the observation is
// corrupted.
//
// Models (sim.depth_noise):
// - none: the clean image.
// - gaussian: additive N(0, std) on the normalised depth, clamped to [0, 1] (thesis §7.2.3,
//   std 0.05 there).
// - stereo: an active-stereo camera of the RealSense D435 class, in metres (z = d * max range):
//   1. occlusion shadows: where neighbouring pixels differ by more than edge_jump (relative to
//      the nearer), the farther pixel is seen by one imager only and reads "no return" with
//      probability edge_dropout;
//   2. range error: z += N(0, range_k * z^2) (stereo error grows with the square of range:
//      sigma_z = z^2 * sigma_disparity / (focal * baseline); the D435's "< 2 % at 2 m" is
//      range_k = 0.01 /m);
//   3. quantisation: disparity comes in steps, so 1/z is rounded to multiples of
//      inverse_depth_step (1/m; 0.1 px of disparity over 425 px * 50 mm is 0.0047 /m, a
//      depth step of 0.47 m at 10 m);
//   4. speckle: with probability speckle a pixel is a false match, uniform between the min
//      range and its true depth (stereo mismatches read nearer, never beyond the surface);
//   5. dropout: each pixel reads "no return" with probability dropout, and Poisson(holes)
//      discs of radius hole_radius (a fraction of the image width) per frame do too
//      (textureless patches, IR saturation).
//   "No return" reads no_return (normalised): 1.0 (far) is what a driver's zeros become in the
//   usual pipeline, and what IP-Basic (nets/depth_filter.h) treats as empty and fills.
// Latency: the observation at step t is the frame of step t - latency_steps (the episode's
// first frame until enough have been rendered).
//
// Randomness comes from the caller's generator (the env's, seeded per episode), so an episode
// replays exactly.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "sim/task.h"

namespace navrl::sim {

enum class DepthNoiseModel { kNone, kGaussian, kStereo };

// "none", "gaussian" or "stereo"; throws std::invalid_argument naming the choices otherwise.
DepthNoiseModel depth_noise_model_from_name(const std::string& name);
const char* depth_noise_model_name(DepthNoiseModel model);

struct StereoNoiseParams {
  double edge_jump = 0.1;              // relative depth step that makes an occlusion edge
  double edge_dropout = 0.5;           // probability the far side of such an edge is lost
  double range_k = 0.01;               // sigma_z = range_k * z^2 [1/m]
  double inverse_depth_step = 0.0047;  // quantum of 1/z [1/m] (0: no quantisation)
  double speckle = 0.002;              // probability of a false (nearer) match per pixel
  double dropout = 0.01;               // probability of no return per pixel
  double holes = 2.0;                  // mean number of no-return discs per frame
  double hole_radius = 0.03;           // disc radius [fraction of the image width]
  float no_return = 1.0f;              // normalised value of a pixel without a depth
};

struct DepthSensorParams {
  DepthNoiseModel model = DepthNoiseModel::kNone;
  double gaussian_std = 0.0;  // gaussian: N(0, std) on normalised depth
  StereoNoiseParams stereo;
  int latency_steps = 0;  // frames of delay (one frame per RL step)
};

// Corrupts one normalised image in place with the stereo model; `scratch` is resized to the
// image (the occlusion mask).
void apply_stereo_noise(const StereoNoiseParams& p, const CameraModel& camera, std::mt19937_64& rng,
                        float* depth, std::vector<std::uint8_t>& scratch);

// Additive N(0, std), clamped to [0, 1].
void apply_gaussian_noise(double std, std::mt19937_64& rng, float* depth, std::size_t n);

// The noise of `params` (its model, not its latency) on one image in place.
void apply_depth_noise(const DepthSensorParams& params, const CameraModel& camera,
                       std::mt19937_64& rng, float* depth, std::vector<std::uint8_t>& scratch);

// The sensor of one env: noise plus latency over preallocated frames.
class DepthSensor {
 public:
  DepthSensor(const DepthSensorParams& params, const CameraModel& camera);

  // True when the observation is the clean image (no noise, no latency): the env then renders
  // straight into the observation and skips the copy.
  bool identity() const { return identity_; }
  const DepthSensorParams& params() const { return params_; }

  // Starts an episode: the latency buffer restarts from the next frame.
  void reset() { frames_seen_ = 0; }
  // One rendered frame in (clean, width x height normalised), the observation out.
  void observe(const float* clean, float* observed, std::mt19937_64& rng);

 private:
  DepthSensorParams params_;
  CameraModel camera_;
  bool identity_;
  std::size_t pixels_;
  std::vector<float> ring_;  // (latency_steps + 1) noisy frames, oldest overwritten
  std::uint64_t frames_seen_ = 0;
  std::vector<std::uint8_t> scratch_;
};

}  // namespace navrl::sim
