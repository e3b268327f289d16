#include "nets/vae.h"

#include <ATen/Parallel.h>
#include <ATen/autocast_mode.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace navrl::nets {
namespace {

namespace nn = torch::nn;

// A transposed conv to one channel with stride 1 and padding p, computed directly:
// y[n][0][i][j] = b + sum_c,kh,kw x[n][c][i+p-kh][j+p-kw] w[c][0][kh][kw]. oneDNN runs this
// shape (the decoder's last layer, 16 -> 1 at full resolution) at a few GFLOP/s, as its
// blocked kernels pad the one channel to 16. Here each input row that reaches output row i
// is copied into a zero-padded row, and all k taps of one kernel row are summed into the
// output row in one pass, a loop the compiler vectorises (an AVX-512 clone where the CPU has
// it). `pad` holds w + 2p floats.
__attribute__((target_clones("avx512f", "default"))) void deconv_one_channel_row(
    const float* x, int c, int h, int w, const float* wt, int k, int p, float b, int i, float* y,
    float* pad) {
  std::fill(y, y + w, b);
  std::fill(pad, pad + w + 2 * p, 0.f);
  for (int ch = 0; ch < c; ++ch) {
    for (int kh = 0; kh < k; ++kh) {
      const int r = i + p - kh;
      if (r < 0 || r >= h) continue;
      std::copy_n(x + (static_cast<std::size_t>(ch) * h + r) * w, w, pad + p);
      const float* v = wt + (ch * k + kh) * k;
      // y[j] += sum_kw v[kw] x[j + p - kw] = sum_kw v[kw] pad[j + 2p - kw]
      if (k == 5 && p == 2) {
        for (int j = 0; j < w; ++j) {
          y[j] += v[0] * pad[j + 4] + v[1] * pad[j + 3] + v[2] * pad[j + 2] + v[3] * pad[j + 1] +
                  v[4] * pad[j];
        }
      } else {
        for (int kw = 0; kw < k; ++kw) {
          const float vk = v[kw];
          const float* src = pad + 2 * p - kw;
          for (int j = 0; j < w; ++j) y[j] += vk * src[j];
        }
      }
    }
  }
}

// x [N, C, H, W] fp32 contiguous, weight [C, 1, k, k]: y [N, 1, H, W] fp32.
torch::Tensor deconv_one_channel(const torch::Tensor& x, const torch::Tensor& weight,
                                 const torch::Tensor& bias, int padding) {
  const int n = static_cast<int>(x.size(0)), c = static_cast<int>(x.size(1));
  const int h = static_cast<int>(x.size(2)), w = static_cast<int>(x.size(3));
  const int k = static_cast<int>(weight.size(2));
  const torch::Tensor wt = weight.to(torch::kFloat32).contiguous();
  const float b = bias.defined() ? bias.to(torch::kFloat32).item<float>() : 0.f;
  torch::Tensor y = torch::empty({n, 1, h, w}, x.options().dtype(torch::kFloat32));
  const float* xp = x.data_ptr<float>();
  const float* wp = wt.data_ptr<float>();
  float* yp = y.data_ptr<float>();
  at::parallel_for(0, static_cast<std::int64_t>(n) * h, 16, [&](std::int64_t r0, std::int64_t r1) {
    std::vector<float> pad(static_cast<std::size_t>(w) + 2 * padding);
    for (std::int64_t r = r0; r < r1; ++r) {
      const int img = static_cast<int>(r / h), i = static_cast<int>(r % h);
      deconv_one_channel_row(xp + static_cast<std::size_t>(img) * c * h * w, c, h, w, wp, k,
                             padding, b, i, yp + (static_cast<std::size_t>(img) * h + i) * w,
                             pad.data());
    }
  });
  return y;
}

// The transposed convolution y = C^T x, with C = conv2d(., W, stride, padding): C^T is conv2d's
// input gradient, so forward = backward-data of C with x as the output gradient; then
// dL/dx = C dL/dy (a conv2d forward) and dL/dW = conv2d's weight gradient with input dL/dy and
// output gradient x (<dL/dy, C_W^T x> = <C_W dL/dy, x>).
class DeconvByConvGrad : public torch::autograd::Function<DeconvByConvGrad> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x_in,
                               const torch::Tensor& w_in, const torch::Tensor& b_in,
                               std::vector<std::int64_t> stride, std::vector<std::int64_t> padding,
                               std::vector<std::int64_t> output_padding) {
    // convolution_backward is not an autocast op: under CpuBf16Autocast cast here, as autocast
    // casts conv2d's arguments. The gradients go back to the fp32 weights in backward().
    const bool bf16 =
        at::autocast::is_cpu_enabled() && at::autocast::get_autocast_cpu_dtype() == at::kBFloat16;
    const auto cast = [&](const torch::Tensor& t) {
      return bf16 && t.defined() ? t.to(at::kBFloat16) : t;
    };
    const torch::Tensor x = cast(x_in), w = cast(w_in), b = cast(b_in);
    const std::int64_t h =
        (x.size(2) - 1) * stride[0] - 2 * padding[0] + w.size(2) + output_padding[0];
    const std::int64_t wd =
        (x.size(3) - 1) * stride[1] - 2 * padding[1] + w.size(3) + output_padding[1];
    torch::Tensor y;
    const bool float_input = x.scalar_type() == at::kFloat || x.scalar_type() == at::kBFloat16;
    if (float_input && w.size(1) == 1 && w.size(2) == w.size(3) && stride[0] == 1 &&
        stride[1] == 1 && padding[0] == padding[1] && h == x.size(2) && wd == x.size(3)) {
      // One output channel, stride 1, same size (the last layer): fp32, whatever x's type.
      y = deconv_one_channel(x_in.to(torch::kFloat32).contiguous(), w_in, b_in,
                             static_cast<int>(padding[0]));
    } else {
      // conv2d's "input": only its shape and options are read by the input gradient.
      const torch::Tensor shape = torch::empty({x.size(0), w.size(1), h, wd}, x.options());
      y = std::get<0>(at::convolution_backward(x, shape, w, c10::nullopt, stride, padding, {1, 1},
                                               false, {0, 0}, 1, {true, false, false}));
      if (b.defined()) y.add_(b.view({1, -1, 1, 1}));
    }
    ctx->save_for_backward({x, w});
    ctx->saved_data["stride"] = stride;
    ctx->saved_data["padding"] = padding;
    ctx->saved_data["has_bias"] = b.defined();
    ctx->saved_data["x_type"] = static_cast<std::int64_t>(x_in.scalar_type());
    ctx->saved_data["w_type"] = static_cast<std::int64_t>(w_in.scalar_type());
    return y;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& x = saved[0];
    const torch::Tensor& w = saved[1];
    const std::vector<std::int64_t> stride = ctx->saved_data["stride"].toIntVector();
    const std::vector<std::int64_t> padding = ctx->saved_data["padding"].toIntVector();
    const torch::Tensor gy = grads[0].to(x.scalar_type()).contiguous();
    const auto x_type = static_cast<at::ScalarType>(ctx->saved_data["x_type"].toInt());
    const auto w_type = static_cast<at::ScalarType>(ctx->saved_data["w_type"].toInt());
    const torch::Tensor gx = torch::conv2d(gy, w, {}, stride, padding).to(x_type);
    const torch::Tensor gw =
        std::get<1>(at::convolution_backward(x, gy, w, c10::nullopt, stride, padding, {1, 1}, false,
                                             {0, 0}, 1, {false, true, false}))
            .to(w_type);
    const torch::Tensor gb = ctx->saved_data["has_bias"].toBool()
                                 ? gy.sum({0, 2, 3}, false, at::kFloat).to(w_type)
                                 : torch::Tensor();
    return {gx, gw, gb, torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

// Output size of a stride-2 convolution with padding p and kernel k.
int conv_out(int in, int kernel, int stride, int padding) {
  return (in + 2 * padding - kernel) / stride + 1;
}

// Padding p and output padding op of a transposed conv that maps `in` to exactly `out`:
// out = (in - 1) s - 2p + k + op, op < s; the smallest p that works.
std::pair<int, int> deconv_padding(int in, int out, int kernel, int stride) {
  for (int p = 0; p <= kernel; ++p) {
    const int op = out - ((in - 1) * stride - 2 * p + kernel);
    if (op >= 0 && op < stride) return {p, op};
  }
  throw std::invalid_argument("VAE decoder: no padding maps " + std::to_string(in) + " to " +
                              std::to_string(out) + " with kernel " + std::to_string(kernel));
}

nn::ConvTranspose2d make_deconv(int in_ch, int out_ch, int kernel, int stride,
                                std::pair<int, int> from, std::pair<int, int> to) {
  const auto [ph, oph] = deconv_padding(from.first, to.first, kernel, stride);
  const auto [pw, opw] = deconv_padding(from.second, to.second, kernel, stride);
  return nn::ConvTranspose2d(nn::ConvTranspose2dOptions(in_ch, out_ch, kernel)
                                 .stride(stride)
                                 .padding({ph, pw})
                                 .output_padding({oph, opw}));
}

}  // namespace

std::string encoder_architecture(int height, int width) {
  return "vae_encoder/" + std::to_string(height) + "x" + std::to_string(width) + "/latent" +
         std::to_string(kLatentDim);
}

std::vector<std::pair<int, int>> encoder_feature_sizes(int height, int width) {
  std::vector<std::pair<int, int>> s;
  int h = height, w = width;
  for (int i = 0; i < 2; ++i) {  // conv1, conv2: 5x5, stride 2, padding 2
    h = conv_out(h, 5, 2, 2);
    w = conv_out(w, 5, 2, 2);
    s.emplace_back(h, w);
  }
  for (int i = 0; i < 3; ++i) {  // residual blocks: 3x3, stride 2, padding 1
    h = conv_out(h, 3, 2, 1);
    w = conv_out(w, 3, 2, 1);
    s.emplace_back(h, w);
  }
  if (h < 1 || w < 1) throw std::invalid_argument("VAE: image too small for five stride-2 stages");
  return s;
}

ResBlockImpl::ResBlockImpl(int in, int out) {
  bn1 = register_module("bn1", nn::BatchNorm2d(in));
  conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(2).padding(1)));
  bn2 = register_module("bn2", nn::BatchNorm2d(out));
  conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(out, out, 3).padding(1)));
  shortcut = register_module("shortcut", nn::Conv2d(nn::Conv2dOptions(in, out, 1).stride(2)));
}

torch::Tensor ResBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = conv1(torch::relu(bn1(x)));
  y = conv2(torch::relu(bn2(y)));
  return y + shortcut(x);
}

VaeEncoderImpl::VaeEncoderImpl(int h, int w) : height(h), width(w) {
  const auto sizes = encoder_feature_sizes(h, w);
  flat_dim = 128 * sizes.back().first * sizes.back().second;
  conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(1, 32, 5).stride(2).padding(2)));
  conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(32, 32, 5).stride(2).padding(2)));
  block1 = register_module("block1", ResBlock(32, 32));
  block2 = register_module("block2", ResBlock(32, 64));
  block3 = register_module("block3", ResBlock(64, 128));
  fc1 = register_module("fc1", nn::Linear(flat_dim, 128));
  fc2 = register_module("fc2", nn::Linear(128, 2 * kLatentDim));
}

torch::Tensor VaeEncoderImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = torch::relu(conv1(x));
  y = conv2(y);
  y = block3(block2(block1(y)));
  y = torch::relu(y).flatten(1);
  return fc2(torch::relu(fc1(y)));
}

VaeDecoderImpl::VaeDecoderImpl(int h, int w) : height(h), width(w) {
  const auto s = encoder_feature_sizes(h, w);  // s[0] conv1 ... s[4] block3
  last_h = s[4].first;
  last_w = s[4].second;
  fc1 = register_module("fc1", nn::Linear(kLatentDim, 128));
  fc2 = register_module("fc2", nn::Linear(128, 128 * last_h * last_w));
  const std::pair<int, int> image{h, w};
  deconv = register_module("deconv",
                           nn::Sequential(make_deconv(128, 128, 3, 1, s[4], s[4]), nn::ReLU(),
                                          make_deconv(128, 64, 5, 2, s[4], s[3]), nn::ReLU(),
                                          make_deconv(64, 64, 6, 2, s[3], s[2]), nn::ReLU(),
                                          make_deconv(64, 32, 6, 2, s[2], s[1]), nn::ReLU(),
                                          make_deconv(32, 32, 5, 2, s[1], s[0]), nn::ReLU(),
                                          make_deconv(32, 16, 6, 2, s[0], image), nn::ReLU(),
                                          make_deconv(16, 1, 5, 1, image, image), nn::Sigmoid()));
}

torch::Tensor VaeDecoderImpl::forward(const torch::Tensor& z) {
  torch::Tensor y = torch::relu(fc2(torch::relu(fc1(z)))).view({-1, 128, last_h, last_w});
  // deconv's modules hold the parameters (and so the blob layout); the transposed convs run
  // through conv_transpose2d_by_conv, the activations as they are.
  for (auto& layer : *deconv) {
    if (const auto* d = layer.ptr()->as<nn::ConvTranspose2dImpl>()) {
      y = conv_transpose2d_by_conv(y, d->weight, d->bias, d->options.stride(),
                                   c10::get<torch::ExpandingArray<2>>(d->options.padding()),
                                   d->options.output_padding());
    } else if (layer.ptr()->as<nn::SigmoidImpl>()) {
      // In fp32 even under CpuBf16Autocast: a bf16 sigmoid rounds everything above ~0.998 to
      // 1, where the clamped BCE has no gradient.
      y = torch::sigmoid(y.to(at::kFloat));
    } else {
      y = layer.forward(y);
    }
  }
  return y;
}

VaeImpl::VaeImpl(int height, int width) {
  encoder = register_module("encoder", VaeEncoder(height, width));
  decoder = register_module("decoder", VaeDecoder(height, width));
}

VaeOutput VaeImpl::forward(const torch::Tensor& x, bool sample) {
  VaeOutput out;
  const torch::Tensor stats = encoder(x);
  out.mu = stats.narrow(1, 0, kLatentDim);
  out.log_var = stats.narrow(1, kLatentDim, kLatentDim);
  out.z = sample ? out.mu + torch::exp(0.5 * out.log_var) * torch::randn_like(out.mu) : out.mu;
  out.reconstruction = decoder(out.z);
  return out;
}

std::string VaeImpl::architecture() const {
  return "vae/" + std::to_string(encoder->height) + "x" + std::to_string(encoder->width) +
         "/latent" + std::to_string(kLatentDim);
}

CpuBf16Autocast::CpuBf16Autocast(bool on) : on_(on) {
  if (!on_) return;
  was_enabled_ = at::autocast::is_cpu_enabled();
  was_dtype_ = at::autocast::get_autocast_cpu_dtype();
  at::autocast::set_cpu_enabled(true);
  at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
  at::autocast::increment_nesting();
}

CpuBf16Autocast::~CpuBf16Autocast() {
  if (!on_) return;
  // The bf16 weight copies are cached for one scope: the next step's weights have changed.
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  at::autocast::set_cpu_enabled(was_enabled_);
  at::autocast::set_autocast_cpu_dtype(was_dtype_);
}

std::int64_t parameter_count(const torch::nn::Module& m) {
  std::int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

torch::Tensor conv_transpose2d_by_conv(const torch::Tensor& x, const torch::Tensor& weight,
                                       const torch::Tensor& bias, torch::IntArrayRef stride,
                                       torch::IntArrayRef padding,
                                       torch::IntArrayRef output_padding) {
  if (x.dim() != 4 || weight.dim() != 4 || x.size(1) != weight.size(0) || stride.size() != 2 ||
      padding.size() != 2 || output_padding.size() != 2) {
    throw std::invalid_argument(
        "conv_transpose2d_by_conv: expected x [N, C, H, W], weight [C, out, kh, kw] and 2-D "
        "stride, padding and output padding");
  }
  return DeconvByConvGrad::apply(x.contiguous(), weight, bias, stride.vec(), padding.vec(),
                                 output_padding.vec());
}

}  // namespace navrl::nets
