// The depth sensor model: each stereo effect alone against its closed form, latency, and
// determinism. Images are small (64 x 36) flat scenes so the expected values are exact.
#include "sim/depth_sensor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "config/config.h"
#include "config/config_io.h"
#include "config/depth_sensor_config.h"

namespace navrl::sim {
namespace {

CameraModel camera() {
  CameraModel c;
  c.width = 64;
  c.height = 36;
  c.min_range_m = 0.2;
  c.max_range_m = 10.0;
  return c;
}

// Every effect off; each test turns on the one it checks.
StereoNoiseParams quiet() {
  StereoNoiseParams p;
  p.edge_dropout = 0;
  p.range_k = 0;
  p.inverse_depth_step = 0;
  p.speckle = 0;
  p.dropout = 0;
  p.holes = 0;
  return p;
}

std::vector<float> flat(float z_m) {
  const CameraModel c = camera();
  return std::vector<float>(static_cast<std::size_t>(c.width * c.height),
                            static_cast<float>(z_m / c.max_range_m));
}

double fraction_equal(const std::vector<float>& d, float v) {
  return static_cast<double>(std::count(d.begin(), d.end(), v)) / static_cast<double>(d.size());
}

TEST(StereoNoise, RangeErrorGrowsWithTheSquareOfRange) {
  // sigma_z = k z^2: 0.04 m at 2 m and 0.36 m at 6 m for k = 0.01 /m. Over 20 frames of 2304
  // pixels the sample sd is within ~1 % of sigma; 5 % is the tolerance.
  StereoNoiseParams p = quiet();
  p.range_k = 0.01;
  std::vector<std::uint8_t> scratch;
  for (const double z : {2.0, 6.0}) {
    std::mt19937_64 rng(7);
    double sum = 0, sum2 = 0;
    std::size_t n = 0;
    for (int frame = 0; frame < 20; ++frame) {
      std::vector<float> d = flat(static_cast<float>(z));
      apply_stereo_noise(p, camera(), rng, d.data(), scratch);
      for (float x : d) {
        const double e = x * 10.0 - z;
        sum += e;
        sum2 += e * e;
        ++n;
      }
    }
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    EXPECT_NEAR(sd, 0.01 * z * z, 0.05 * 0.01 * z * z) << "z = " << z;
    EXPECT_NEAR(mean, 0.0, 0.01 * z * z * 0.05) << "z = " << z;
  }
}

TEST(StereoNoise, QuantisationRoundsInverseDepthToItsStep) {
  // 1/z of every output is a multiple of the step: at 7.3 m, 1/z = 0.13699 /m, the nearest
  // multiple of 0.0047 is 29 * 0.0047 = 0.1363 /m, z = 7.3368 m.
  StereoNoiseParams p = quiet();
  p.inverse_depth_step = 0.0047;
  std::mt19937_64 rng(1);
  std::vector<std::uint8_t> scratch;
  std::vector<float> d = flat(7.3f);
  apply_stereo_noise(p, camera(), rng, d.data(), scratch);
  EXPECT_NEAR(d[0] * 10.0, 1.0 / (29 * 0.0047), 1e-5);
  for (float x : d) EXPECT_EQ(x, d[0]);
}

TEST(StereoNoise, OcclusionEdgesLoseTheirFarSideOnly) {
  // Left half at 2 m, right half at 8 m: the step (6 m) is far above 10 % of 2 m, so with
  // edge_dropout 1 the first far column reads no return and nothing else changes.
  StereoNoiseParams p = quiet();
  p.edge_dropout = 1.0;
  const CameraModel c = camera();
  std::vector<float> d = flat(8.0f);
  for (int r = 0; r < c.height; ++r)
    for (int col = 0; col < c.width / 2; ++col) d[r * c.width + col] = 0.2f;
  std::vector<float> clean = d;
  std::mt19937_64 rng(3);
  std::vector<std::uint8_t> scratch;
  apply_stereo_noise(p, c, rng, d.data(), scratch);
  for (int r = 0; r < c.height; ++r) {
    for (int col = 0; col < c.width; ++col) {
      const std::size_t i = static_cast<std::size_t>(r * c.width + col);
      if (col == c.width / 2) {
        EXPECT_EQ(d[i], p.no_return) << r << "," << col;
      } else {
        EXPECT_EQ(d[i], clean[i]) << r << "," << col;
      }
    }
  }
}

TEST(StereoNoise, SmallDepthStepsAreNotEdges) {
  // 5 % between neighbours is below the 10 % edge threshold.
  StereoNoiseParams p = quiet();
  p.edge_dropout = 1.0;
  const CameraModel c = camera();
  std::vector<float> d = flat(4.0f);
  for (int r = 0; r < c.height; ++r)
    for (int col = 0; col < c.width / 2; ++col) d[r * c.width + col] = 0.42f;
  std::mt19937_64 rng(3);
  std::vector<std::uint8_t> scratch;
  apply_stereo_noise(p, c, rng, d.data(), scratch);
  EXPECT_EQ(fraction_equal(d, p.no_return), 0.0);
}

TEST(StereoNoise, DropoutAndHolesRemoveTheirShareOfPixels) {
  // Dropout 0.1 alone: 10 % of the pixels (binomial sd over 100 frames: 0.06 %). Holes alone:
  // Poisson(4) discs of radius 0.05 * 64 = 3.2 px, ~32 px each (pi r^2), 4 * 32 / 2304 = 5.6 %
  // before overlaps and image borders (which lower it).
  const CameraModel c = camera();
  std::vector<std::uint8_t> scratch;
  {
    StereoNoiseParams p = quiet();
    p.dropout = 0.1;
    p.no_return = 0.0f;  // distinguishable from the 0.5 of the scene
    std::mt19937_64 rng(11);
    double dropped = 0;
    for (int frame = 0; frame < 100; ++frame) {
      std::vector<float> d = flat(5.0f);
      apply_stereo_noise(p, c, rng, d.data(), scratch);
      dropped += fraction_equal(d, 0.0f);
    }
    EXPECT_NEAR(dropped / 100, 0.1, 0.003);
  }
  {
    StereoNoiseParams p = quiet();
    p.holes = 4;
    p.hole_radius = 0.05;
    p.no_return = 0.0f;
    std::mt19937_64 rng(12);
    double dropped = 0;
    for (int frame = 0; frame < 400; ++frame) {
      std::vector<float> d = flat(5.0f);
      apply_stereo_noise(p, c, rng, d.data(), scratch);
      dropped += fraction_equal(d, 0.0f);
    }
    EXPECT_GT(dropped / 400, 0.04);
    EXPECT_LT(dropped / 400, 0.056);
  }
}

TEST(StereoNoise, SpeckleReadsNearerNeverBeyondTheSurface) {
  StereoNoiseParams p = quiet();
  p.speckle = 0.2;
  std::mt19937_64 rng(5);
  std::vector<std::uint8_t> scratch;
  std::vector<float> d = flat(6.0f);
  apply_stereo_noise(p, camera(), rng, d.data(), scratch);
  std::size_t speckled = 0;
  for (float x : d) {
    EXPECT_LE(x, 0.6f);
    EXPECT_GE(x, 0.02f);  // the min range, 0.2 m
    if (x < 0.6f) ++speckled;
  }
  EXPECT_NEAR(static_cast<double>(speckled) / d.size(), 0.2, 0.03);
}

TEST(StereoNoise, NoMatchOutsideTheRangeReadsNoReturn) {
  // Clean 1.0 (nothing within range) and 0.0 (nearer than the min range) both become the
  // no-return reading; a range error that carries a pixel past the max range does too.
  StereoNoiseParams p = quiet();
  p.no_return = 0.0f;
  std::vector<float> d = {1.0f, 0.0f, 0.5f};
  CameraModel c = camera();
  c.width = 3;
  c.height = 1;
  std::mt19937_64 rng(1);
  std::vector<std::uint8_t> scratch;
  apply_stereo_noise(p, c, rng, d.data(), scratch);
  EXPECT_EQ(d[0], 0.0f);
  EXPECT_EQ(d[1], 0.0f);
  EXPECT_EQ(d[2], 0.5f);
}

TEST(DepthSensor, TheSameGeneratorStateGivesTheSameFrame) {
  DepthSensorParams p;
  p.model = DepthNoiseModel::kStereo;
  const std::vector<float> clean = flat(3.0f);
  std::vector<float> a(clean.size()), b(clean.size());
  DepthSensor s1(p, camera()), s2(p, camera());
  std::mt19937_64 r1(42), r2(42);
  s1.observe(clean.data(), a.data(), r1);
  s2.observe(clean.data(), b.data(), r2);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, clean);
}

TEST(DepthSensor, LatencyShowsTheFrameOfLStepsAgoAndRestartsPerEpisode) {
  // Frames k = 0, 1, 2, ... read 0.1 (k + 1); with a latency of 2 the observations are
  // frame 0, 0, 0, 1, 2, ...; after reset() the new episode's first frame shows at once.
  DepthSensorParams p;
  p.latency_steps = 2;
  DepthSensor s(p, camera());
  EXPECT_FALSE(s.identity());
  std::mt19937_64 rng(0);
  std::vector<float> out(flat(1.0f).size());
  const int expected_frame[] = {0, 0, 0, 1, 2, 3};
  for (int k = 0; k < 6; ++k) {
    const std::vector<float> clean = flat(static_cast<float>(k + 1));
    s.observe(clean.data(), out.data(), rng);
    EXPECT_FLOAT_EQ(out[5], 0.1f * (expected_frame[k] + 1)) << "step " << k;
  }
  s.reset();
  const std::vector<float> first = flat(9.0f);
  s.observe(first.data(), out.data(), rng);
  EXPECT_FLOAT_EQ(out[0], 0.9f);
}

TEST(DepthSensor, AnIdealSensorIsTheIdentity) {
  DepthSensorParams p;
  EXPECT_TRUE(DepthSensor(p, camera()).identity());
  p.model = DepthNoiseModel::kGaussian;
  EXPECT_TRUE(DepthSensor(p, camera()).identity());  // std 0
  p.gaussian_std = 0.05;
  EXPECT_FALSE(DepthSensor(p, camera()).identity());
}

TEST(DepthSensorConfig, ModelsAndKeysReachTheParameters) {
  SimConfig s;
  s.depth_noise = "stereo";
  s.stereo_range_k = 0.02;
  s.stereo_no_return = 0.0;
  s.depth_latency_steps = 1;
  const DepthSensorParams p = depth_sensor_params(s);
  EXPECT_EQ(p.model, DepthNoiseModel::kStereo);
  EXPECT_EQ(p.stereo.range_k, 0.02);
  EXPECT_EQ(p.stereo.no_return, 0.0f);
  EXPECT_EQ(p.latency_steps, 1);
  EXPECT_THROW(depth_noise_model_from_name("kinect"), std::invalid_argument);
}

TEST(DepthSensorConfig, AGaussianStdWithoutTheGaussianModelIsRefused) {
  Config c;
  c.sim.depth_noise_std = 0.05;
  try {
    c.validate();
    FAIL() << "expected a ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sim.depth_noise=gaussian"), std::string::npos)
        << e.what();
  }
  c.sim.depth_noise = "gaussian";
  EXPECT_NO_THROW(c.validate());
}

}  // namespace
}  // namespace navrl::sim
