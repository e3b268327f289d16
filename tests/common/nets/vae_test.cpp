// Networks: appendix-B parameter counts and shapes, the fast preset, blobs, and the decoder's
// transposed convolutions through conv2d's kernels.
#include "nets/vae.h"

#include <gtest/gtest.h>

#include "nets/actor_critic.h"
#include "nets/folded_encoder.h"
#include "nets/net_blob.h"
#include "nets/vae_loss.h"

namespace navrl::nets {
namespace {

using Shape = std::vector<std::int64_t>;

Shape shape(const torch::Tensor& t) { return t.sizes().vec(); }

TEST(Vae, ThesisPresetMatchesAppendixBParameterCounts) {
  Vae vae(270, 480);
  EXPECT_EQ(parameter_count(*vae->encoder), 2562496);  // table B.1
  EXPECT_EQ(parameter_count(*vae->decoder), 2855649);  // table B.2
  EXPECT_EQ(parameter_count(*vae), 5418145);
  // Per layer, in table order (weights + biases; BatchNorm: weight + bias).
  EXPECT_EQ(parameter_count(*vae->encoder->conv1), 832);
  EXPECT_EQ(parameter_count(*vae->encoder->conv2), 25632);
  EXPECT_EQ(parameter_count(*vae->encoder->block1), 64 + 9248 + 64 + 9248 + 1056);
  EXPECT_EQ(parameter_count(*vae->encoder->block2), 64 + 18496 + 128 + 36928 + 2112);
  EXPECT_EQ(parameter_count(*vae->encoder->block3), 128 + 73856 + 256 + 147584 + 8320);
  EXPECT_EQ(parameter_count(*vae->encoder->fc1), 2211968);
  EXPECT_EQ(parameter_count(*vae->encoder->fc2), 16512);
  EXPECT_EQ(parameter_count(*vae->decoder->fc1), 8320);
  EXPECT_EQ(parameter_count(*vae->decoder->fc2), 2229120);
}

TEST(Vae, ThesisPresetMatchesAppendixBOutputShapes) {
  torch::NoGradGuard no_grad;
  Vae vae(270, 480);
  vae->eval();
  const torch::Tensor x = torch::rand({2, 1, 270, 480});
  auto& e = *vae->encoder;
  const torch::Tensor c1 = e.conv1(x);
  EXPECT_EQ(shape(c1), (Shape{2, 32, 135, 240}));
  const torch::Tensor c2 = e.conv2(c1);
  EXPECT_EQ(shape(c2), (Shape{2, 32, 68, 120}));
  const torch::Tensor b1 = e.block1(c2);
  EXPECT_EQ(shape(b1), (Shape{2, 32, 34, 60}));
  const torch::Tensor b2 = e.block2(b1);
  EXPECT_EQ(shape(b2), (Shape{2, 64, 17, 30}));
  const torch::Tensor b3 = e.block3(b2);
  EXPECT_EQ(shape(b3), (Shape{2, 128, 9, 15}));
  EXPECT_EQ(shape(e.forward(x)), (Shape{2, 128}));  // mu || log sigma^2

  // Decoder: B.2's shapes layer by layer.
  auto& d = *vae->decoder;
  torch::Tensor y = d.fc2(d.fc1(torch::zeros({2, 64})));
  EXPECT_EQ(shape(y), (Shape{2, 17280}));
  y = y.view({-1, 128, 9, 15});
  const std::vector<Shape> expected = {{2, 128, 9, 15},  {2, 64, 17, 30},   {2, 64, 34, 60},
                                       {2, 32, 68, 120}, {2, 32, 135, 240}, {2, 16, 270, 480},
                                       {2, 1, 270, 480}};
  std::size_t k = 0;
  for (const auto& module : d.deconv->children()) {
    if (auto* conv = module->as<torch::nn::ConvTranspose2dImpl>()) {
      y = conv->forward(y);
      ASSERT_LT(k, expected.size());
      EXPECT_EQ(shape(y), expected[k]) << "transposed conv " << k;
      ++k;
    }
  }
  EXPECT_EQ(k, expected.size());
  const VaeOutput out = vae->forward(x, false);
  EXPECT_EQ(shape(out.reconstruction), (Shape{2, 1, 270, 480}));
  EXPECT_GE(out.reconstruction.min().item<float>(), 0.0f);
  EXPECT_LE(out.reconstruction.max().item<float>(), 1.0f);
}

TEST(Vae, FastPresetKeepsTheLayerPattern) {
  torch::NoGradGuard no_grad;
  Vae vae(72, 128);
  vae->eval();
  EXPECT_EQ(encoder_feature_sizes(72, 128),
            (std::vector<std::pair<int, int>>{{36, 64}, {18, 32}, {9, 16}, {5, 8}, {3, 4}}));
  EXPECT_EQ(vae->encoder->flat_dim, 128 * 3 * 4);
  const VaeOutput out = vae->forward(torch::rand({3, 1, 72, 128}), true);
  EXPECT_EQ(shape(out.mu), (Shape{3, 64}));
  EXPECT_EQ(shape(out.log_var), (Shape{3, 64}));
  EXPECT_EQ(shape(out.reconstruction), (Shape{3, 1, 72, 128}));
  EXPECT_EQ(vae->architecture(), "vae/72x128/latent64");
}

TEST(ActorCritic, LayersAndOutputs) {
  ActorCritic ac;
  // 77*256+256 + 256*128+128 + 128*64+64 + (64*3+3) + (64+1) + 3 (log sigma).
  EXPECT_EQ(parameter_count(*ac), 19968 + 32896 + 8256 + 195 + 65 + 3);
  const PolicyOutput out = ac->forward(torch::zeros({5, 77}));
  EXPECT_EQ(shape(out.mean), (Shape{5, 3}));
  EXPECT_EQ(shape(out.value), (Shape{5, 1}));
  EXPECT_EQ(shape(out.log_std), (Shape{3}));
}

TEST(ActorCritic, GaussianLogProbMatchesClosedForm) {
  // N(0, 1) at a = (0, 0, 0): 3 * (-log(2 pi) / 2) = -2.75682.
  const torch::Tensor lp =
      gaussian_log_prob(torch::zeros({1, 3}), torch::zeros({3}), torch::zeros({1, 3}));
  EXPECT_NEAR(lp.item<double>(), -1.5 * std::log(2 * M_PI), 1e-6);
  // sigma = e^-1, a - m = 0.5 per dim: 3 * (-0.5^2 / (2 e^-2) + 1 - log(2 pi) / 2).
  const double per = -0.25 / (2 * std::exp(-2.0)) + 1.0 - 0.5 * std::log(2 * M_PI);
  const torch::Tensor lp2 =
      gaussian_log_prob(torch::zeros({1, 3}), torch::full({3}, -1.0), torch::full({1, 3}, 0.5));
  EXPECT_NEAR(lp2.item<double>(), 3 * per, 1e-5);
}

TEST(NetBlob, RoundTripIsBitExactIncludingBatchNormStatistics) {
  torch::manual_seed(1);
  Vae a(72, 128);
  a->train();
  {
    torch::NoGradGuard g;
    a->forward(torch::rand({4, 1, 72, 128}));  // moves the BatchNorm running statistics
  }
  const auto blob = save_module(*a, a->architecture());
  torch::manual_seed(2);
  Vae b(72, 128);
  load_module(*b, b->architecture(), blob);
  const auto pa = a->named_parameters(), pb = b->named_parameters();
  for (const auto& item : pa) EXPECT_TRUE(torch::equal(item.value(), pb[item.key()])) << item.key();
  const auto ba = a->named_buffers(), bb = b->named_buffers();
  for (const auto& item : ba) EXPECT_TRUE(torch::equal(item.value(), bb[item.key()])) << item.key();
  EXPECT_EQ(save_module(*b, b->architecture()), blob);  // the bytes, too
  EXPECT_EQ(blob_architecture(blob), "vae/72x128/latent64");
}

TEST(NetBlob, WrongArchitectureOrCorruptBlobIsRefused) {
  Vae fast(72, 128);
  const auto blob = save_module(*fast, fast->architecture());
  Vae other(144, 256);
  try {
    load_module(*other, other->architecture(), blob);
    FAIL();
  } catch (const BlobError& e) {
    EXPECT_NE(std::string(e.what()).find("expected 'vae/144x256/latent64'"), std::string::npos);
  }
  std::vector<std::uint8_t> cut(blob.begin(), blob.begin() + static_cast<long>(blob.size() / 2));
  EXPECT_THROW(load_module(*fast, fast->architecture(), cut), BlobError);
  EXPECT_THROW(blob_architecture({1, 2, 3}), BlobError);
  ActorCritic ac;
  EXPECT_THROW(load_module(*ac, ac->architecture(), blob), BlobError);
}

TEST(NetBlob, OptimizerStateRoundTrips) {
  ActorCritic ac;
  torch::optim::Adam adam(ac->parameters(), torch::optim::AdamOptions(1e-3));
  ac->forward(torch::ones({2, 77})).value.sum().backward();
  adam.step();
  const auto blob = save_optimizer(adam);
  torch::optim::Adam adam2(ac->parameters(), torch::optim::AdamOptions(1e-3));
  load_optimizer(adam2, blob);
  EXPECT_EQ(save_optimizer(adam2), blob);
}

double relative_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a - b).abs().max() / a.abs().max()).item<double>();
}

// Every transposed conv of both presets' decoders: conv_transpose2d_by_conv gives libtorch's
// values and gradients (x, weight, bias) to fp32 rounding. Measured ~1e-7 forward and up to
// ~7e-5 for the 16 -> 1 layer's weight gradient (sums over 130k pixels per weight; prototype in
// PyTorch 1.13); a wrong stride, padding, flip or transposition gives O(1).
TEST(Vae, DecoderTransposedConvsEqualLibtorchsWithGradients) {
  for (auto [h, w] : {std::pair{72, 128}, std::pair{270, 480}}) {
    torch::manual_seed(5);
    Vae vae(h, w);
    torch::Tensor x =
        torch::relu(torch::randn({2, 128, vae->decoder->last_h, vae->decoder->last_w}));
    int layers = 0;
    for (auto& layer : *vae->decoder->deconv) {
      const auto* d = layer.ptr()->as<torch::nn::ConvTranspose2dImpl>();
      if (d == nullptr) continue;
      ++layers;
      const auto& o = d->options;
      const torch::Tensor xa = x.detach().requires_grad_(), xb = x.detach().requires_grad_();
      const torch::Tensor ref = torch::conv_transpose2d(
          xa, d->weight, d->bias, o.stride(), c10::get<torch::ExpandingArray<2>>(o.padding()),
          o.output_padding());
      const torch::Tensor got = conv_transpose2d_by_conv(
          xb, d->weight, d->bias, o.stride(), c10::get<torch::ExpandingArray<2>>(o.padding()),
          o.output_padding());
      ASSERT_EQ(shape(got), shape(ref)) << h << "x" << w << " layer " << layers;
      EXPECT_LE(relative_diff(ref, got), 1e-5) << h << "x" << w << " layer " << layers;
      const torch::Tensor g = torch::randn_like(ref);
      const auto ga = torch::autograd::grad({ref}, {xa, d->weight, d->bias}, {g});
      const auto gb = torch::autograd::grad({got}, {xb, d->weight, d->bias}, {g});
      for (int k = 0; k < 3; ++k) {
        EXPECT_LE(relative_diff(ga[k], gb[k]), 2e-4)
            << h << "x" << w << " layer " << layers << " gradient " << k;
      }
      x = torch::relu(ref.detach());
    }
    EXPECT_EQ(layers, 7);
  }
}

TEST(Vae, DecoderForwardEqualsItsModulesSequence) {
  torch::manual_seed(6);
  Vae vae(72, 128);
  torch::NoGradGuard no_grad;
  const torch::Tensor z = torch::randn({3, kLatentDim});
  const torch::Tensor y = torch::relu(vae->decoder->fc2(torch::relu(vae->decoder->fc1(z))));
  const torch::Tensor ref =
      vae->decoder->deconv->forward(y.view({-1, 128, vae->decoder->last_h, vae->decoder->last_w}));
  EXPECT_LE(relative_diff(ref, vae->decoder->forward(z)), 1e-5);
}

TEST(Vae, TransposedConvByConvRefusesOtherShapes) {
  const torch::Tensor w = torch::randn({4, 2, 3, 3});
  EXPECT_THROW(conv_transpose2d_by_conv(torch::randn({1, 3, 5, 5}), w, {}, {2, 2}, {1, 1}, {0, 0}),
               std::invalid_argument);
  EXPECT_THROW(conv_transpose2d_by_conv(torch::randn({4, 5, 5}), w, {}, {2, 2}, {1, 1}, {0, 0}),
               std::invalid_argument);
}

// Depth-like images: a floor gradient, boxes at several depths, far background at 1.
torch::Tensor structured_depth(int n, int h, int w) {
  torch::Tensor x = torch::ones({n, 1, h, w});
  for (int i = 0; i < n; ++i) {
    for (int r = h / 2; r < h; ++r) x[i][0][r].fill_(1.0 - 0.9 * (r - h / 2) / (h / 2.0));
    for (int b = 0; b < 3; ++b) {
      const int x0 = (17 * (i + 1) * (b + 2)) % (w - w / 4),
                y0 = (11 * (i + 2) * (b + 1)) % (h / 2);
      x[i][0].narrow(0, y0, h / 3).narrow(1, x0, w / 5).fill_(0.2 + 0.2 * b);
    }
  }
  return x;
}

struct LossAndGradients {
  double loss = 0;
  std::vector<torch::Tensor> grads;
};

// The default loss (BCE, depth-weighted, edge, KL) on `x`, decoding mu, and the gradient of
// every parameter; the forward pass under CpuBf16Autocast(bf16).
LossAndGradients loss_and_gradients(Vae& vae, const torch::Tensor& x, bool bf16) {
  VaeOutput out;
  {
    CpuBf16Autocast autocast(bf16);
    out = vae->forward(x, /*sample=*/false);
  }
  VaeLossParams p;
  const torch::Tensor mask = (x < 0.5).to(torch::kFloat32);
  const VaeLossTerms t = vae_loss(out.reconstruction.to(torch::kFloat32), x, mask,
                                  out.mu.to(torch::kFloat32), out.log_var.to(torch::kFloat32), p);
  vae->zero_grad();
  t.total.backward();
  LossAndGradients r;
  r.loss = t.total.item<double>();
  for (const auto& param : vae->parameters()) r.grads.push_back(param.grad().clone());
  return r;
}

// Issue #19 part 5: bf16 mixed-precision training steps give fp32's loss and gradients within
// bf16's rounding. Measured at 128x72 (random init, structured images, the default loss):
// loss within 2e-5; all gradients together 0.2 % off (relative L2, dominated by the
// decoder's); per tensor the decoder's 0.02-10 % and cosine >= 0.9948, the encoder's 2-29 %
// and cosine >= 0.956: the error grows as the gradient flows back through the bf16 layers
// (each rounds its input gradient to 8 bits), as in any bf16 autocast. Bounds: loss 0.1 %,
// overall 1 %, per tensor cosine 0.99 (decoder) and 0.93 (encoder); and not fp32's exactly
// (the bf16 kernels ran). Biases that feed a BatchNorm have no gradient in exact arithmetic
// (fp32 gives rounding noise, norm ~1e-7) and are skipped.
TEST(Vae, Bf16MixedPrecisionGivesFp32sLossAndGradients) {
  if (!cpu_has_avx512_bf16()) GTEST_SKIP() << "this CPU has no AVX512-BF16";
  torch::manual_seed(8);
  Vae vae(72, 128);
  vae->train();
  const torch::Tensor x = structured_depth(4, 72, 128);
  const LossAndGradients f = loss_and_gradients(vae, x, false);
  const LossAndGradients b = loss_and_gradients(vae, x, true);
  EXPECT_NEAR(b.loss, f.loss, 1e-3 * std::abs(f.loss));
  ASSERT_EQ(b.grads.size(), f.grads.size());
  const std::size_t encoder_tensors = vae->encoder->parameters().size();
  double diff2 = 0, norm2 = 0;
  int compared = 0;
  for (std::size_t i = 0; i < f.grads.size(); ++i) {
    ASSERT_EQ(b.grads[i].scalar_type(), torch::kFloat32) << "parameter " << i;
    diff2 += (b.grads[i] - f.grads[i]).pow(2).sum().item<double>();
    norm2 += f.grads[i].pow(2).sum().item<double>();
    const double norm = f.grads[i].norm().item<double>();
    if (norm < 1e-5) continue;  // a bias before a BatchNorm
    ++compared;
    const double cos =
        (b.grads[i] * f.grads[i]).sum().item<double>() / (b.grads[i].norm().item<double>() * norm);
    EXPECT_GE(cos, i < encoder_tensors ? 0.93 : 0.99)
        << "parameter " << i << (i < encoder_tensors ? " (encoder)" : " (decoder)");
  }
  const double rel = std::sqrt(diff2 / norm2);
  std::cout << "bf16 vs fp32: loss " << b.loss << " vs " << f.loss << ", gradients relative L2 "
            << rel << " over " << f.grads.size() << " tensors\n";
  EXPECT_EQ(compared, static_cast<int>(f.grads.size()) - 3);  // the three blocks' conv1 biases
  EXPECT_LE(rel, 0.01);
  EXPECT_GT(rel, 1e-5) << "bf16 gave fp32's gradients: the bf16 kernels did not run";
}

TEST(Vae, Bf16AutocastEndsWithItsScope) {
  if (!cpu_has_avx512_bf16()) GTEST_SKIP() << "this CPU has no AVX512-BF16";
  torch::manual_seed(9);
  Vae vae(72, 128);
  torch::NoGradGuard no_grad;
  const torch::Tensor x = structured_depth(1, 72, 128);
  {
    CpuBf16Autocast autocast(true);
    EXPECT_EQ(vae->encoder->forward(x).scalar_type(), torch::kBFloat16);
    EXPECT_EQ(vae->forward(x, false).reconstruction.scalar_type(), torch::kFloat32);
  }
  EXPECT_EQ(vae->encoder->forward(x).scalar_type(), torch::kFloat32);
  CpuBf16Autocast off(false);
  EXPECT_EQ(vae->encoder->forward(x).scalar_type(), torch::kFloat32);
}

}  // namespace
}  // namespace navrl::nets
