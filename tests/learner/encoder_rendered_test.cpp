// The fast encoder path equals libtorch on depth images the simulator renders (the issue's
// second set next to the random images of tests/common/nets/encoder_inference_test.cpp), and
// the bf16 kernels stay close to it with the committed, trained encoder.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <fstream>
#include <iterator>

#include "actors/env_pool.h"
#include "nets/encoder_inference.h"
#include "nets/folded_encoder.h"
#include "nets/net_blob.h"
#include "nets/vae.h"
#include "nets/vae_inference.h"

namespace navrl {
namespace {

// 100 fast-preset frames: 10 envs in level-`level` worlds, 10 steps of forward flight.
std::vector<float> rendered_frames(int level, std::uint64_t seed) {
  SimConfig sim;
  sim.level = level;
  actors::EnvPool pool(actors::make_env_params(sim), 10, seed, 0);
  pool.reset_all();
  std::vector<float> images;
  const std::vector<float> forward(10 * 3, 0.6f);
  for (int t = 0; t < 10; ++t) {
    images.insert(images.end(), pool.depth(), pool.depth() + 10 * 72 * 128);
    pool.step(forward.data());
  }
  return images;
}

double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, double(std::abs(a[i] - b[i])));
  return m;
}

TEST(EncoderOnRenderedImages, FastPathEqualsLibtorchWithin1e4) {
  std::vector<float> images = rendered_frames(6, 5);
  // A randomly initialised encoder whose BatchNorm statistics moved off (0, 1).
  torch::manual_seed(3);
  nets::VaeEncoder enc(72, 128);
  enc->train();
  {
    torch::NoGradGuard g;
    for (int i = 0; i < 3; ++i) enc->forward(torch::from_blob(images.data(), {100, 1, 72, 128}));
  }
  const auto blob = nets::save_module(*enc, enc->architecture());
  auto ref = nets::make_torch_encoder(blob, 72, 128);
  auto fast = nets::make_fast_encoder(blob, 72, 128);
  std::vector<float> a(100 * 64), b(100 * 64);
  ref->mu(images.data(), 100, a.data());
  fast->mu(images.data(), 100, b.data());
  const double max_diff = max_abs_diff(a, b);
  std::cout << fast->name() << " vs libtorch on 100 rendered images: max |d mu| = " << max_diff
            << "\n";
  EXPECT_LE(max_diff, 1e-4);
}

// The committed fast-preset encoder (deploy/models/vae_128x72.blob, what the reference policy
// flies with) on frames from levels 2 and 6: bf16 keeps mu within 2 % of its scale (measured
// on Zen 5: max |d mu| 0.0072 and 0.0064 against max |mu| 6.4 and 5.2, 0.11-0.12 %).
TEST(EncoderOnRenderedImages, Bf16StaysCloseToFp32WithTheTrainedEncoder) {
  if (!nets::cpu_has_avx512_bf16()) GTEST_SKIP() << "this CPU has no AVX512-BF16";
  const std::string path = std::string(NAVRL_SOURCE_DIR) + "/deploy/models/vae_128x72.blob";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path;
  const std::vector<std::uint8_t> vae((std::istreambuf_iterator<char>(in)),
                                      std::istreambuf_iterator<char>());
  const auto blob = nets::encoder_blob_of(vae, 72, 128);
  auto fp32 = nets::make_fast_encoder(blob, 72, 128, nets::EncoderPrecision::kFp32);
  auto bf16 = nets::make_fast_encoder(blob, 72, 128, nets::EncoderPrecision::kBf16);
  for (int level : {2, 6}) {
    std::vector<float> images = rendered_frames(level, 9);
    std::vector<float> a(100 * 64), b(100 * 64);
    fp32->mu(images.data(), 100, a.data());
    bf16->mu(images.data(), 100, b.data());
    double scale = 0;
    for (float v : a) scale = std::max(scale, double(std::abs(v)));
    const double diff = max_abs_diff(a, b);
    std::cout << "level " << level << ", 100 rendered images: max |mu| " << scale
              << ", bf16 vs fp32 max |d mu| " << diff << " (" << 100 * diff / scale << " %)\n";
    EXPECT_GT(scale, 0.5);
    EXPECT_GT(diff, 0.0);
    EXPECT_LE(diff, 0.02 * scale);
  }
}

}  // namespace
}  // namespace navrl
