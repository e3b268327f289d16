#include "sim/depth_sensor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace navrl::sim {

DepthNoiseModel depth_noise_model_from_name(const std::string& name) {
  if (name == "none") return DepthNoiseModel::kNone;
  if (name == "gaussian") return DepthNoiseModel::kGaussian;
  if (name == "stereo") return DepthNoiseModel::kStereo;
  throw std::invalid_argument("depth noise model '" + name +
                              "' is not known; expected none, gaussian or stereo");
}

const char* depth_noise_model_name(DepthNoiseModel model) {
  switch (model) {
    case DepthNoiseModel::kNone:
      return "none";
    case DepthNoiseModel::kGaussian:
      return "gaussian";
    case DepthNoiseModel::kStereo:
      return "stereo";
  }
  return "?";
}

void apply_gaussian_noise(double std, std::mt19937_64& rng, float* depth, std::size_t n) {
  if (std <= 0) return;
  std::normal_distribution<float> noise(0.0f, static_cast<float>(std));
  for (std::size_t i = 0; i < n; ++i) depth[i] = std::clamp(depth[i] + noise(rng), 0.0f, 1.0f);
}

namespace {

// The per-pixel draws of one frame: a xoshiro256** stream seeded by one draw of the caller's
// generator, so an episode still replays exactly. mt19937_64 with std::normal_distribution
// per pixel was 55 % of a 128x72 actor's time (perf, training with sim.depth_noise=stereo).
class FrameRng {
 public:
  explicit FrameRng(std::uint64_t seed) {
    for (std::uint64_t& word : s_) {  // splitmix64
      std::uint64_t z = (seed += 0x9E3779B97F4A7C15ULL);
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      word = z ^ (z >> 31);
    }
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9, t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 24 bits.
  float unit() { return static_cast<float>(next() >> 40) * 0x1.0p-24f; }
  // N(0, 1) by Box-Muller in float, both values of a pair used (|x| <= 5.8: u1 >= 2^-24).
  float normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const float r = std::sqrt(-2.0f * std::log(1.0f - unit()));
    const float angle = 6.2831853f * unit();
    spare_ = r * std::sin(angle);
    has_spare_ = true;
    return r * std::cos(angle);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  float spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace

void apply_stereo_noise(const StereoNoiseParams& p, const CameraModel& camera, std::mt19937_64& rng,
                        float* depth, std::vector<std::uint8_t>& scratch) {
  const int w = camera.width, h = camera.height;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const float max_m = static_cast<float>(camera.max_range_m);
  const float min_m = static_cast<float>(camera.min_range_m);
  FrameRng frame_rng(rng());
  const auto has_depth = [](float d) { return d > 0.0f && d < 1.0f; };

  // 1. Occlusion shadows, from the clean image before anything else changes it.
  scratch.assign(n, 0);
  std::uint8_t* shadow = scratch.data();
  const auto edge = [&](std::size_t a, std::size_t b) {
    if (!has_depth(depth[a]) || !has_depth(depth[b])) return;
    const float near = std::min(depth[a], depth[b]), far = std::max(depth[a], depth[b]);
    if (far - near > p.edge_jump * near && frame_rng.unit() < p.edge_dropout) {
      shadow[depth[a] > depth[b] ? a : b] = 1;
    }
  };
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * w + c;
      if (c + 1 < w) edge(i, i + 1);
      if (r + 1 < h) edge(i, i + static_cast<std::size_t>(w));
    }
  }

  // 2-5 per pixel, in float. Stereo matches nothing nearer than the min range or beyond the
  // max range.
  const float speckle = static_cast<float>(p.speckle);
  const float lost = static_cast<float>(p.speckle + p.dropout);
  const float range_k = static_cast<float>(p.range_k);
  const float step = static_cast<float>(p.inverse_depth_step);
  const float per_step = step > 0 ? 1.0f / step : 0.0f;
  for (std::size_t i = 0; i < n; ++i) {
    if (shadow[i] || !has_depth(depth[i])) {
      depth[i] = p.no_return;
      continue;
    }
    float z_m = depth[i] * max_m;
    const float u = frame_rng.unit();
    if (u < speckle) {
      z_m = min_m + frame_rng.unit() * (z_m - min_m);
    } else if (u < lost) {
      depth[i] = p.no_return;
      continue;
    } else {
      z_m += range_k * z_m * z_m * frame_rng.normal();
    }
    if (step > 0 && z_m > 0) {
      const float inv = std::nearbyint(per_step / z_m) * step;
      z_m = inv > 0 ? 1.0f / inv : max_m + 1;
    }
    depth[i] = (z_m < min_m || z_m >= max_m) ? p.no_return : z_m / max_m;
  }

  // Holes: no-return discs.
  if (p.holes > 0 && p.hole_radius > 0) {
    const int count = std::poisson_distribution<int>(p.holes)(rng);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const double radius_px = p.hole_radius * w;
    const int reach = static_cast<int>(std::ceil(radius_px));
    for (int k = 0; k < count; ++k) {
      const double cr = unit(rng) * h, cc = unit(rng) * w;
      const int r0 = std::max(0, static_cast<int>(cr) - reach);
      const int r1 = std::min(h - 1, static_cast<int>(cr) + reach);
      const int c0 = std::max(0, static_cast<int>(cc) - reach);
      const int c1 = std::min(w - 1, static_cast<int>(cc) + reach);
      for (int r = r0; r <= r1; ++r) {
        for (int c = c0; c <= c1; ++c) {
          const double dr = r + 0.5 - cr, dc = c + 0.5 - cc;
          if (dr * dr + dc * dc <= radius_px * radius_px) {
            depth[static_cast<std::size_t>(r) * w + c] = p.no_return;
          }
        }
      }
    }
  }
}

void apply_depth_noise(const DepthSensorParams& params, const CameraModel& camera,
                       std::mt19937_64& rng, float* depth, std::vector<std::uint8_t>& scratch) {
  switch (params.model) {
    case DepthNoiseModel::kNone:
      break;
    case DepthNoiseModel::kGaussian:
      apply_gaussian_noise(params.gaussian_std, rng, depth,
                           static_cast<std::size_t>(camera.width) * camera.height);
      break;
    case DepthNoiseModel::kStereo:
      apply_stereo_noise(params.stereo, camera, rng, depth, scratch);
  }
}

DepthSensor::DepthSensor(const DepthSensorParams& params, const CameraModel& camera)
    : params_(params),
      camera_(camera),
      identity_(params.latency_steps == 0 &&
                (params.model == DepthNoiseModel::kNone ||
                 (params.model == DepthNoiseModel::kGaussian && params.gaussian_std <= 0))),
      pixels_(static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height)) {
  if (params.latency_steps < 0) {
    throw std::invalid_argument("depth sensor: latency_steps must be >= 0");
  }
  if (params.latency_steps > 0) {
    ring_.assign(pixels_ * static_cast<std::size_t>(params.latency_steps + 1), 1.0f);
  }
}

void DepthSensor::observe(const float* clean, float* observed, std::mt19937_64& rng) {
  const std::size_t slots = static_cast<std::size_t>(params_.latency_steps) + 1;
  // The noisy frame of this step goes straight to the output, or into its ring slot.
  float* frame = slots == 1 ? observed : ring_.data() + (frames_seen_ % slots) * pixels_;
  std::copy(clean, clean + pixels_, frame);
  apply_depth_noise(params_, camera_, rng, frame, scratch_);
  if (slots > 1) {
    const std::uint64_t lag = static_cast<std::uint64_t>(params_.latency_steps);
    const std::uint64_t shown = frames_seen_ >= lag ? frames_seen_ - lag : 0;
    const float* src = ring_.data() + (shown % slots) * pixels_;
    std::copy(src, src + pixels_, observed);
  }
  ++frames_seen_;
}

}  // namespace navrl::sim
