// Actor-side encoder inference: the fast fp32 paths (AVX-512 kernels, OpenCV graph) reproduce
// libtorch's mu, the bf16 kernels stay within bf16 rounding of them, batching changes nothing,
// and blobs of another architecture are refused.
#include "nets/encoder_inference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "nets/folded_encoder.h"
#include "nets/net_blob.h"
#include "nets/roofline.h"
#include "nets/vae.h"

namespace navrl::nets {
namespace {

constexpr int kFastH = 72, kFastW = 128;       // fast preset
constexpr int kThesisH = 270, kThesisW = 480;  // thesis preset
// Tolerance of a fast path vs libtorch. All compute in fp32 but sum in different orders and
// fold BatchNorm into the weights; with |mu| ~ 0.2 the differences observed are < 1e-6, so 1e-4
// leaves margin while any layout or folding error shifts mu by ~1e-2 or more (dropping the
// folded bn2 alone: 0.15).
constexpr float kFastTolerance = 1e-4f;

// A randomly initialised encoder whose BatchNorm layers are far from the identity: random
// affine parameters and running statistics moved away from (0, 1) by train-mode forwards,
// so that folding BatchNorm into convolutions is really exercised.
std::vector<std::uint8_t> random_encoder_blob(int height, int width, std::uint64_t seed) {
  torch::manual_seed(seed);
  VaeEncoder encoder(height, width);
  torch::NoGradGuard no_grad;
  for (const auto& m : encoder->modules(/*include_self=*/false)) {
    if (auto* bn = m->as<torch::nn::BatchNorm2d>()) {
      bn->weight.uniform_(0.5, 1.5);
      bn->bias.uniform_(-0.3, 0.3);
      bn->options.momentum(0.5);  // move the running statistics quickly
    }
  }
  encoder->train();
  for (int i = 0; i < 6; ++i) encoder->forward(torch::rand({4, 1, height, width}) * 0.8 + 0.1);
  return save_module(*encoder, encoder_architecture(height, width));
}

using Images = std::vector<float>;  // [n][height][width]

Images random_images(int n, int height, int width, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  Images images(static_cast<std::size_t>(n) * height * width);
  for (float& v : images) v = u(rng);
  return images;
}

// Depth-like scenes without the renderer: a background gradient (floor/sky), a few boxes at
// constant or slanted depth, saturated far regions (1) and holes (0), as the normalised depth
// camera produces them.
Images structured_images(int n, int height, int width, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::uniform_int_distribution<int> row(0, height - 1), col(0, width - 1), boxes(1, 6);
  Images images(static_cast<std::size_t>(n) * height * width);
  for (int k = 0; k < n; ++k) {
    float* img = images.data() + static_cast<std::size_t>(k) * height * width;
    const float top = u(rng), bottom = u(rng);
    for (int r = 0; r < height; ++r) {
      const float depth = top + (bottom - top) * static_cast<float>(r) / (height - 1);
      std::fill_n(img + r * width, width, depth);
    }
    for (int b = boxes(rng); b > 0; --b) {
      int r0 = row(rng), r1 = row(rng), c0 = col(rng), c1 = col(rng);
      if (r0 > r1) std::swap(r0, r1);
      if (c0 > c1) std::swap(c0, c1);
      const int kind = b % 4;
      const float depth = u(rng), slope = (u(rng) - 0.5f) / width;
      for (int r = r0; r <= r1; ++r) {
        for (int c = c0; c <= c1; ++c) {
          float& v = img[r * width + c];
          switch (kind) {
            case 0:
              v = 0.f;
              break;  // hole (no return / too close)
            case 1:
              v = 1.f;
              break;  // beyond the maximum range
            case 2:
              v = depth;
              break;
            default:
              v = std::clamp(depth + slope * (c - c0), 0.f, 1.f);
              break;
          }
        }
      }
    }
  }
  return images;
}

std::vector<float> run(EncoderInference& e, const Images& images, int batch) {
  const int pixels = e.height() * e.width();
  const int n = static_cast<int>(images.size() / pixels);
  std::vector<float> mu(static_cast<std::size_t>(n) * kLatentDim);
  for (int i = 0; i < n; i += batch) {
    const int b = std::min(batch, n - i);
    e.mu(images.data() + static_cast<std::size_t>(i) * pixels, b, mu.data() + i * kLatentDim);
  }
  return mu;
}

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  float m = 0.f;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

float max_abs(const std::vector<float>& a) {
  float m = 0.f;
  for (float v : a) m = std::max(m, std::abs(v));
  return m;
}

// Every fast implementation this CPU can run: the OpenCV graph always, the AVX-512 kernels
// where available (make_fast_encoder picks them then).
std::vector<std::unique_ptr<EncoderInference>> fast_paths(const std::vector<std::uint8_t>& blob,
                                                          int height, int width) {
  const FoldedEncoder weights = fold_encoder(blob, height, width);
  std::vector<std::unique_ptr<EncoderInference>> paths;
  paths.push_back(make_opencv_encoder(weights));
  if (cpu_has_avx512()) paths.push_back(make_avx512_encoder(weights));
  return paths;
}

// fast_paths plus the bf16 kernels where this CPU has AVX512-BF16 (they match fp32 only to
// bf16 rounding, below).
std::vector<std::unique_ptr<EncoderInference>> all_fast_paths(const std::vector<std::uint8_t>& blob,
                                                              int height, int width) {
  auto paths = fast_paths(blob, height, width);
  if (cpu_has_avx512_bf16()) {
    paths.push_back(make_avx512_encoder(fold_encoder(blob, height, width), /*bf16=*/true));
  }
  return paths;
}

void expect_fast_matches_torch(int height, int width, const Images& images,
                               std::uint64_t model_seed) {
  const auto blob = random_encoder_blob(height, width, model_seed);
  const auto torch_mu = run(*make_torch_encoder(blob, height, width), images, 10);
  // mu must be far from zero, or a tolerance of 1e-4 would prove nothing.
  EXPECT_GT(max_abs(torch_mu), 0.05f);
  for (const auto& fast : fast_paths(blob, height, width)) {
    const float diff = max_abs_diff(torch_mu, run(*fast, images, 10));
    EXPECT_LE(diff, kFastTolerance) << fast->name();
    std::printf("[          ] %s %dx%d, %zu images: max |mu| %.4f, max |dmu| %.3g\n", fast->name(),
                height, width, torch_mu.size() / kLatentDim, max_abs(torch_mu), diff);
  }
}

TEST(EncoderInference, FastMatchesTorchOnRandomImagesAtFastPreset) {
  expect_fast_matches_torch(kFastH, kFastW, random_images(100, kFastH, kFastW, 1), 11);
}

TEST(EncoderInference, FastMatchesTorchOnStructuredImagesAtFastPreset) {
  expect_fast_matches_torch(kFastH, kFastW, structured_images(100, kFastH, kFastW, 2), 12);
}

TEST(EncoderInference, FastMatchesTorchAtThesisPreset) {
  Images images = random_images(4, kThesisH, kThesisW, 3);
  const Images structured = structured_images(4, kThesisH, kThesisW, 4);
  images.insert(images.end(), structured.begin(), structured.end());
  expect_fast_matches_torch(kThesisH, kThesisW, images, 13);
}

TEST(EncoderInference, BatchesGiveTheSameMuAsOneByOne) {
  const auto blob = random_encoder_blob(kFastH, kFastW, 14);
  const Images images = structured_images(16, kFastH, kFastW, 5);
  auto encoders = all_fast_paths(blob, kFastH, kFastW);
  encoders.push_back(make_torch_encoder(blob, kFastH, kFastW));
  for (const auto& e : encoders) {
    const auto one_by_one = run(*e, images, 1);
    // Batched kernels may block the sums differently; anything beyond rounding is a bug.
    // Batch 8 also covers the AVX-512 path's groups of 3 images for the linear layers (3+3+2).
    EXPECT_LE(max_abs_diff(run(*e, images, 8), one_by_one), 1e-6f) << e->name();
    EXPECT_EQ(run(*e, images, 1), one_by_one) << e->name() << " is not deterministic";
  }
}

TEST(EncoderInference, RefusesBlobOfAnotherArchitecture) {
  const auto fast_blob = random_encoder_blob(kFastH, kFastW, 15);
  EXPECT_THROW(make_torch_encoder(fast_blob, kThesisH, kThesisW), BlobError);
  EXPECT_THROW(make_fast_encoder(fast_blob, kThesisH, kThesisW), BlobError);
  Vae vae(kFastH, kFastW);  // the whole VAE is another architecture than its encoder
  const auto vae_blob = save_module(*vae, vae->architecture());
  EXPECT_THROW(make_torch_encoder(vae_blob, kFastH, kFastW), BlobError);
  EXPECT_THROW(make_fast_encoder(vae_blob, kFastH, kFastW), BlobError);
}

TEST(EncoderInference, ReportsItsShapeAndADistinctName) {
  const auto blob = random_encoder_blob(kFastH, kFastW, 16);
  auto encoders = all_fast_paths(blob, kFastH, kFastW);
  encoders.push_back(make_torch_encoder(blob, kFastH, kFastW));
  for (std::size_t i = 0; i < encoders.size(); ++i) {
    EXPECT_EQ(encoders[i]->height(), kFastH);
    EXPECT_EQ(encoders[i]->width(), kFastW);
    for (std::size_t j = 0; j < i; ++j) EXPECT_STRNE(encoders[i]->name(), encoders[j]->name());
  }
}

TEST(EncoderInference, FastEncoderIsTheFastestPathThisCpuRuns) {
  const auto blob = random_encoder_blob(kFastH, kFastW, 17);
  EXPECT_STREQ(make_fast_encoder(blob, kFastH, kFastW)->name(),
               cpu_has_avx512() ? "avx512_direct" : "opencv_dnn");
}

// bf16 rounds the image, each convolution's input and weights and fc1's to an 8-bit mantissa
// (relative error <= 2^-9) and sums in fp32. Through eight convolutions and fc1 the error in mu
// stays a small fraction of mu's own scale; a packing or pairing error (a pair's two weights
// swapped, a channel shifted) moves mu by its own scale (a pair's weights swapped:
// 105-128 %). Measured on Zen 5 with these random encoders: 0.65-0.95 % of max |mu|.
constexpr float kBf16RelativeTolerance = 0.02f;

void expect_bf16_close_to_fp32(int height, int width, const Images& images,
                               std::uint64_t model_seed) {
  if (!cpu_has_avx512_bf16()) GTEST_SKIP() << "this CPU has no AVX512-BF16";
  const auto blob = random_encoder_blob(height, width, model_seed);
  const auto fp32 =
      run(*make_fast_encoder(blob, height, width, EncoderPrecision::kFp32), images, 4);
  auto bf16 = make_fast_encoder(blob, height, width, EncoderPrecision::kBf16);
  EXPECT_STREQ(bf16->name(), "avx512_bf16");
  const auto mu = run(*bf16, images, 4);
  const float scale = max_abs(fp32), diff = max_abs_diff(fp32, mu);
  EXPECT_GT(scale, 0.05f);
  EXPECT_LE(diff, kBf16RelativeTolerance * scale);
  EXPECT_GT(diff, 0.f) << "bf16 gave fp32's exact mu: the bf16 kernels did not run";
  std::printf("[          ] bf16 %dx%d, %zu images: max |mu| %.4f, max |dmu| %.3g (%.2f %%)\n",
              height, width, mu.size() / kLatentDim, scale, diff, 100.0 * diff / scale);
}

TEST(EncoderInference, Bf16IsCloseToFp32AtFastPreset) {
  expect_bf16_close_to_fp32(kFastH, kFastW, structured_images(60, kFastH, kFastW, 6), 18);
}

TEST(EncoderInference, Bf16IsCloseToFp32AtThesisPreset) {
  Images images = random_images(3, kThesisH, kThesisW, 7);
  const Images structured = structured_images(5, kThesisH, kThesisW, 8);
  images.insert(images.end(), structured.begin(), structured.end());
  expect_bf16_close_to_fp32(kThesisH, kThesisW, images, 19);
}

// conv1's rows of 5 taps are paired into 3 (one zero weight), so its last pair reads one pixel
// past the kernel, into the image's widened border (conv() checks the reads against the border;
// accuracy could not show a miss, the extra weight being 0). At an odd size the row tiles end
// at other remainders than at the presets.
TEST(EncoderInference, Bf16IsCloseToFp32AtAnOddImageSize) {
  expect_bf16_close_to_fp32(37, 67, structured_images(20, 37, 67, 9), 20);
}

// Counted by hand at 270x480 (output size x out x in x k x k per convolution):
//   conv1 135x240 x 32x1x25, conv2 68x120 x 32x32x25;
//   block1 34x60: shortcut 32x32, conv1 32x32x9, conv2 32x32x9;
//   block2 17x30: shortcut 64x32, conv1 64x32x9, conv2 64x64x9;
//   block3 9x15: shortcut 128x64, conv1 128x64x9, conv2 128x128x9; fc1 17280x128, fc2 128x64.
TEST(Roofline, CountsTheEncodersMultiplyAdds) {
  const FoldedEncoder e =
      fold_encoder(random_encoder_blob(kThesisH, kThesisW, 3), kThesisH, kThesisW);
  const double by_hand =
      135.0 * 240 * 32 * 25 + 68.0 * 120 * 32 * 32 * 25 + 34.0 * 60 * (32 * 32 + 2 * 32 * 32 * 9) +
      17.0 * 30 * (64 * 32 + 64 * 32 * 9 + 64 * 64 * 9) +
      9.0 * 15 * (128 * 64 + 128 * 64 * 9 + 128 * 128 * 9) + 17280.0 * 128 + 128 * 64;
  EXPECT_EQ(encoder_multiply_adds(e), by_hand);
  EXPECT_EQ(by_hand, 336937472.0);
}

TEST(Roofline, MeasuresAPeakForEachInstructionThisCpuHas) {
  const CorePeak p = measure_core_peak(0.05);
  // 16 lanes x 2 FLOP at >= 1 instruction per 4 cycles of a >= 1 GHz core; 0 without it.
  EXPECT_EQ(p.fp32_gflops > 8, cpu_has_avx512()) << p.fp32_gflops;
  EXPECT_EQ(p.bf16_gflops > 16, cpu_has_avx512_bf16()) << p.bf16_gflops;
}

TEST(EncoderPrecision, ParsesTheConfigValueForThisCpu) {
  EXPECT_EQ(encoder_precision("fp32"), EncoderPrecision::kFp32);
  EXPECT_EQ(encoder_precision("auto"),
            cpu_has_avx512_bf16() ? EncoderPrecision::kBf16 : EncoderPrecision::kFp32);
  if (cpu_has_avx512_bf16()) {
    EXPECT_EQ(encoder_precision("bf16"), EncoderPrecision::kBf16);
  } else {
    EXPECT_THROW(encoder_precision("bf16"), std::invalid_argument);
  }
  try {
    encoder_precision("fp16");
    ADD_FAILURE() << "fp16 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected auto, fp32 or bf16"), std::string::npos)
        << e.what();
  }
  EXPECT_STREQ(to_string(EncoderPrecision::kBf16), "bf16");
  EXPECT_STREQ(to_string(EncoderPrecision::kFp32), "fp32");
}

}  // namespace
}  // namespace navrl::nets
