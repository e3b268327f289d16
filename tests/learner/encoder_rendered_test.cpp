// The fast encoder path equals libtorch on depth images the simulator renders (the issue's
// second set next to the random images of tests/common/nets/encoder_inference_test.cpp).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "actors/env_pool.h"
#include "nets/encoder_inference.h"
#include "nets/net_blob.h"
#include "nets/vae.h"

namespace navrl {
namespace {

TEST(EncoderOnRenderedImages, FastPathEqualsLibtorchWithin1e4) {
  // 100 fast-preset frames: 10 envs in level-6 worlds, 10 steps of forward flight.
  SimConfig sim;
  sim.level = 6;
  actors::EnvPool pool(actors::make_env_params(sim), 10, 5, 0);
  pool.reset_all();
  std::vector<float> images;
  const std::vector<float> forward(10 * 3, 0.6f);
  for (int t = 0; t < 10; ++t) {
    images.insert(images.end(), pool.depth(), pool.depth() + 10 * 72 * 128);
    pool.step(forward.data());
  }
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
  double max_diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    max_diff = std::max(max_diff, double(std::abs(a[i] - b[i])));
  std::cout << fast->name() << " vs libtorch on 100 rendered images: max |d mu| = " << max_diff
            << "\n";
  EXPECT_LE(max_diff, 1e-4);
}

}  // namespace
}  // namespace navrl
