// The VAE trainer on depth images rendered by the simulator.
#include "learner/vae_trainer.h"

#include <gtest/gtest.h>

#include <chrono>

#include "actors/env_pool.h"
#include "nets/folded_encoder.h"

namespace navrl::learner {
namespace {

void torch_seed_for_test(std::uint64_t seed) { VaeTrainer::seed_global_rng(seed); }

// 32 fast-preset depth images from level-5 worlds: 8 envs, 4 steps of forward flight.
std::vector<float> rendered_images() {
  SimConfig sim;
  sim.level = 5;
  actors::EnvPool pool(actors::make_env_params(sim), 8, 3, 0);
  pool.reset_all();
  std::vector<float> images;
  const std::vector<float> forward(8 * 3, 0.5f);
  for (int t = 0; t < 4; ++t) {
    images.insert(images.end(), pool.depth(), pool.depth() + 8 * 72 * 128);
    pool.step(forward.data());
  }
  return images;
}

TEST(VaeTrainer, OverfitsThirtyTwoRenderedImages) {
  // Depth-weighted MSE: unlike BCE against non-binary targets it has no entropy floor, and
  // unlike the MAE edge term its gradient shrinks near the optimum, so "falls by 5x"
  // measures fitting (measured here: 4491 -> 507 after 200 steps, 244 images/s with the
  // default vae.precision on the Zen 5, bf16).
  const std::vector<float> images = rendered_images();
  VaeConfig cfg;
  cfg.reconstruction = "mse";
  cfg.edge = false;
  cfg.lr = 1e-3;
  VaeTrainer trainer(72, 128, cfg, 1);
  const double initial = trainer.evaluate(images.data(), 32).total;
  const auto t0 = std::chrono::steady_clock::now();
  VaeLossValues last;
  for (int step = 0; step < 200; ++step) last = trainer.train_step(images.data(), 32);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double final_loss = trainer.evaluate(images.data(), 32).total;
  std::cout << "VAE overfit: loss " << initial << " -> " << final_loss << " in 200 steps, "
            << 200 * 32 / seconds << " images/s\n";
  EXPECT_LT(final_loss, initial / 5.0);
  EXPECT_GT(last.reconstruction, 0.0);
  EXPECT_EQ(trainer.steps(), 200);
}

// vae.precision: bf16 mixed-precision steps fit the images as fp32 steps do. 100 steps of
// batch 32 from the same initial weights and noise, depth-weighted MSE as above, losses
// evaluated in fp32. Measured: 4491 -> fp32 1158, bf16 1098 (-5 %; +8.6 % before a change of
// fp32 summation order in the last layer); bound 20 %.
// (Gradients: Vae.Bf16MixedPrecisionGivesFp32sLossAndGradients.)
TEST(VaeTrainer, Bf16StepsFitLikeFp32Steps) {
  if (!nets::cpu_has_avx512_bf16()) GTEST_SKIP() << "this CPU has no AVX512-BF16";
  const std::vector<float> images = rendered_images();
  double initial = 0, fitted[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    VaeConfig cfg;
    cfg.reconstruction = "mse";
    cfg.edge = false;
    cfg.precision = k == 0 ? "fp32" : "bf16";
    VaeTrainer trainer(72, 128, cfg, 1);
    EXPECT_STREQ(trainer.precision(), cfg.precision.c_str());
    initial = trainer.evaluate(images.data(), 32).total;
    torch_seed_for_test(4);
    for (int step = 0; step < 100; ++step) trainer.train_step(images.data(), 32);
    fitted[k] = trainer.evaluate(images.data(), 32).total;
  }
  std::cout << "VAE fit in 100 steps: " << initial << " -> fp32 " << fitted[0] << ", bf16 "
            << fitted[1] << "\n";
  EXPECT_LT(fitted[0], 0.5 * initial);
  EXPECT_NEAR(fitted[1], fitted[0], 0.2 * fitted[0]);
}

TEST(VaeTrainer, PrecisionIsCheckedAgainstThisCpu) {
  VaeConfig cfg;
  cfg.precision = "fp16";
  try {
    VaeTrainer trainer(72, 128, cfg, 1);
    ADD_FAILURE() << "fp16 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("vae.precision 'fp16'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("auto, fp32 or bf16"), std::string::npos) << e.what();
  }
  cfg.precision = "auto";
  EXPECT_STREQ(VaeTrainer(72, 128, cfg, 1).precision(),
               nets::cpu_has_avx512_bf16() ? "bf16" : "fp32");
  cfg.precision = "bf16";
  if (!nets::cpu_has_avx512_bf16()) {
    EXPECT_THROW(VaeTrainer(72, 128, cfg, 1), std::invalid_argument);
  }
}

TEST(VaeTrainer, CheckpointRestoresExactly) {
  const std::vector<float> images = rendered_images();
  VaeConfig cfg;
  VaeTrainer a(72, 128, cfg, 1);
  for (int i = 0; i < 3; ++i) a.train_step(images.data(), 8);
  const auto ck = a.checkpoint();
  VaeTrainer b(72, 128, cfg, 2);
  b.restore(ck);
  EXPECT_EQ(b.steps(), 3);
  EXPECT_EQ(a.evaluate(images.data(), 8).total, b.evaluate(images.data(), 8).total);
  // Training continues identically (libtorch keys Adam state by tensor address, so the
  // checkpoint bytes themselves differ between processes; the behaviour must not).
  // (train_step reports the loss before its update, so compare the step after.)
  torch_seed_for_test(7);
  a.train_step(images.data(), 8);
  const double la = a.train_step(images.data(), 8).total;
  torch_seed_for_test(7);
  b.train_step(images.data(), 8);
  const double lb = b.train_step(images.data(), 8).total;
  EXPECT_EQ(la, lb);
  EXPECT_EQ(a.encoder_blob(), b.encoder_blob());
  std::vector<std::uint8_t> cut(ck.begin(), ck.begin() + 100);
  EXPECT_THROW(b.restore(cut), std::runtime_error);
  VaeTrainer other(144, 256, cfg, 1);
  EXPECT_THROW(other.restore(ck), std::runtime_error);
}

TEST(VaeTrainer, DenoisingNoisesTheInputsAndKeepsTheCleanTargets) {
  // With vae.denoise the targets are IP-Basic of the clean frames (the same as a plain
  // trainer's), the encoder sees stereo-noised ones (so the same step from the same weights
  // and generator gives another loss), and the training loss against the clean targets
  // falls (train mode, fresh noise every step; measured 4597 -> 2727 in 40 steps, 0.59x).
  const std::vector<float> images = rendered_images();
  Config cfg;
  cfg.vae.denoise = true;
  cfg.vae.reconstruction = "mse";  // falls fastest (VaeTrainer.OverfitsThirtyTwoRenderedImages)
  cfg.vae.edge = false;
  cfg.sim.depth_noise = "stereo";
  cfg.sim.stereo_dropout = 0.05;  // stronger than the default, so the inputs surely differ
  VaeTrainer plain(72, 128, cfg.vae, 1), denoising(72, 128, cfg.vae, 1);
  EXPECT_TRUE(configure_denoising(denoising, cfg, 10.0, 5));
  const std::size_t px = 72 * 128;
  std::vector<float> f_plain(8 * px), f_noisy(8 * px), r(8 * px);
  plain.reconstruct(images.data(), 8, f_plain.data(), r.data());
  denoising.reconstruct(images.data(), 8, f_noisy.data(), r.data());
  EXPECT_EQ(f_plain, f_noisy);
  torch_seed_for_test(3);
  const double first_plain = plain.train_step(images.data(), 8).total;
  torch_seed_for_test(3);
  const double first = denoising.train_step(images.data(), 8).total;
  EXPECT_NE(first_plain, first);
  double last = 0;
  for (int step = 0; step < 40; ++step) {
    const double loss = denoising.train_step(images.data(), 8).total;
    if (step >= 35) last += loss / 5;
  }
  std::cout << "denoising VAE: training loss " << first << " -> " << last << " in 40 steps\n";
  EXPECT_LT(last, 0.8 * first);

  Config off;
  EXPECT_FALSE(configure_denoising(plain, off, 10.0, 5));
  sim::CameraModel wrong;
  wrong.width = 64;
  EXPECT_THROW(denoising.set_input_noise({}, wrong, 1), std::invalid_argument);
}

}  // namespace
}  // namespace navrl::learner
