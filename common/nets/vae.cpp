#include "nets/vae.h"

#include <stdexcept>

namespace navrl::nets {
namespace {

namespace nn = torch::nn;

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
  torch::Tensor y = torch::relu(fc2(torch::relu(fc1(z))));
  return deconv->forward(y.view({-1, 128, last_h, last_w}));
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

std::int64_t parameter_count(const torch::nn::Module& m) {
  std::int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

}  // namespace navrl::nets
