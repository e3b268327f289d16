#include "nets/encoder_inference.h"

#include <torch/torch.h>

#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>

#include "nets/folded_encoder.h"
#include "nets/net_blob.h"
#include "nets/vae.h"

namespace navrl::nets {
namespace {

constexpr int kEncoderOutputs = 2 * kLatentDim;  // mu || log sigma^2

// at::set_num_threads is process-wide: an actor is pinned to one core and steps its envs
// there, so more intra-op threads would only contend with rendering. Set once, before the
// first forward.
void use_one_torch_thread() {
  static std::once_flag once;
  std::call_once(once, [] { at::set_num_threads(1); });
}

VaeEncoder load_encoder(const std::vector<std::uint8_t>& blob, int height, int width) {
  VaeEncoder encoder(height, width);
  load_module(*encoder, encoder_architecture(height, width), blob);
  encoder->eval();
  return encoder;
}

// The reference: libtorch's module forward.
class TorchEncoder final : public EncoderInference {
 public:
  TorchEncoder(const std::vector<std::uint8_t>& blob, int height, int width)
      : encoder_(load_encoder(blob, height, width)) {}

  void mu(const float* depth, int batch, float* mu) override {
    if (batch <= 0) return;
    torch::NoGradGuard no_grad;
    // from_blob wraps the caller's buffer without a copy; the forward never writes its input.
    const torch::Tensor x =
        torch::from_blob(const_cast<float*>(depth), {batch, 1, height(), width()}, torch::kFloat32);
    const torch::Tensor stats = encoder_->forward(x).contiguous();
    const float* src = stats.data_ptr<float>();
    for (int i = 0; i < batch; ++i) {
      std::memcpy(mu + i * kLatentDim, src + i * kEncoderOutputs, kLatentDim * sizeof(float));
    }
  }

  const char* name() const override { return "libtorch"; }
  int height() const override { return encoder_->height; }
  int width() const override { return encoder_->width; }

 private:
  VaeEncoder encoder_;
};

std::vector<float> to_vector(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

// Eval-mode BatchNorm as scale * x + shift, in fp64 so that what is folded rounds only once.
struct Affine64 {
  torch::Tensor scale, shift;  // [C]
};

Affine64 batch_norm_affine(const torch::nn::BatchNorm2d& bn) {
  const auto d = [](const torch::Tensor& t) { return t.detach().to(torch::kFloat64); };
  Affine64 a;
  a.scale = d(bn->weight) / torch::sqrt(d(bn->running_var) + bn->options.eps());
  a.shift = d(bn->bias) - d(bn->running_mean) * a.scale;
  return a;
}

// `then` (optional) is a BatchNorm reading only this convolution's output:
// bn(W * x + b) = (scale W) * x + (scale b + shift).
FoldedConv fold(const torch::nn::Conv2d& c, const Affine64* then = nullptr) {
  torch::Tensor w = c->weight.detach().to(torch::kFloat64);
  torch::Tensor b = c->bias.detach().to(torch::kFloat64);
  if (then != nullptr) {
    w = w * then->scale.view({-1, 1, 1, 1});
    b = b * then->scale + then->shift;
  }
  const auto& o = c->options;
  FoldedConv f;
  f.out_channels = static_cast<int>(o.out_channels());
  f.in_channels = static_cast<int>(o.in_channels());
  f.kernel = static_cast<int>((*o.kernel_size())[0]);
  f.stride = static_cast<int>((*o.stride())[0]);
  f.padding = static_cast<int>(c10::get<torch::ExpandingArray<2>>(o.padding())->at(0));
  f.weight = to_vector(w);
  f.bias = to_vector(b);
  return f;
}

FoldedLinear fold(const torch::nn::Linear& l, int rows) {
  FoldedLinear f;
  f.out_features = rows;
  f.in_features = static_cast<int>(l->options.in_features());
  f.weight = to_vector(l->weight.narrow(0, 0, rows));
  f.bias = to_vector(l->bias.narrow(0, 0, rows));
  return f;
}

FoldedResBlock fold(const ResBlock& r) {
  const Affine64 bn1 = batch_norm_affine(r->bn1), bn2 = batch_norm_affine(r->bn2);
  FoldedResBlock f;
  f.bn1 = {to_vector(bn1.scale), to_vector(bn1.shift)};
  f.conv1 = fold(r->conv1, &bn2);
  f.conv2 = fold(r->conv2);
  f.shortcut = fold(r->shortcut);
  return f;
}

}  // namespace

FoldedEncoder fold_encoder(const std::vector<std::uint8_t>& blob, int height, int width) {
  torch::NoGradGuard no_grad;
  const VaeEncoder e = load_encoder(blob, height, width);
  FoldedEncoder f;
  f.height = height;
  f.width = width;
  f.conv1 = fold(e->conv1);
  f.conv2 = fold(e->conv2);
  f.blocks = {fold(e->block1), fold(e->block2), fold(e->block3)};
  const auto last = encoder_feature_sizes(height, width).back();
  f.final_channels = f.blocks.back().conv2.out_channels;
  f.final_height = last.first;
  f.final_width = last.second;
  f.fc1 = fold(e->fc1, static_cast<int>(e->fc1->options.out_features()));
  f.fc2_mu = fold(e->fc2, kLatentDim);
  return f;
}

std::unique_ptr<EncoderInference> make_torch_encoder(const std::vector<std::uint8_t>& blob,
                                                     int height, int width) {
  use_one_torch_thread();
  return std::make_unique<TorchEncoder>(blob, height, width);
}

// On one core at 270x480 the AVX-512 kernels run ~280 images/s, OpenCV's graph 65-110 and
// libtorch 14-150 (`navrl bench nets`); OpenCV covers CPUs without
// AVX-512.
// bf16 runs the same kernels at ~2x the multiply-adds per instruction.
std::unique_ptr<EncoderInference> make_fast_encoder(const std::vector<std::uint8_t>& blob,
                                                    int height, int width,
                                                    EncoderPrecision precision) {
  const FoldedEncoder weights = fold_encoder(blob, height, width);
  if (precision == EncoderPrecision::kBf16) return make_avx512_encoder(weights, /*bf16=*/true);
  return cpu_has_avx512() ? make_avx512_encoder(weights) : make_opencv_encoder(weights);
}

EncoderPrecision precision_setting(const std::string& key, const std::string& name) {
  if (name == "fp32") return EncoderPrecision::kFp32;
  if (name == "auto") {
    return cpu_has_avx512_bf16() ? EncoderPrecision::kBf16 : EncoderPrecision::kFp32;
  }
  if (name == "bf16") {
    if (!cpu_has_avx512_bf16()) {
      throw std::invalid_argument(key +
                                  " = bf16, but this CPU has no AVX512-BF16; use fp32 or auto");
    }
    return EncoderPrecision::kBf16;
  }
  throw std::invalid_argument(key + " '" + name + "' is not allowed; expected auto, fp32 or bf16");
}

EncoderPrecision encoder_precision(const std::string& name) {
  return precision_setting("actor.encoder_precision", name);
}

const char* to_string(EncoderPrecision p) { return p == EncoderPrecision::kBf16 ? "bf16" : "fp32"; }

}  // namespace navrl::nets
