#pragma once
// The depth VAE of thesis §5.2.2 and appendix B (libtorch). Includes <torch/torch.h>: include
// this header only where the networks are built or trained, never from widely used headers.
//
// Encoder (B.1): conv 5x5/2 (32) -> conv 5x5/2 (32) -> three ResNet8 blocks (32, 64, 128;
// BN-ReLU-conv3x3/2-BN-ReLU-conv3x3 with a 1x1/2 shortcut, DroNet style) -> ReLU -> linear
// (flat -> 128) -> ReLU -> linear (128 -> 128) = mu (64) || log sigma^2 (64).
// Decoder (B.2): linear (64 -> 128) -> linear (128 -> flat) -> reshape to the encoder's last
// feature map -> seven transposed convs back up the encoder's feature-map sizes -> sigmoid.
// For the thesis preset (1x270x480) this is exactly appendix B: encoder 2,562,496 parameters,
// decoder 2,855,649, total 5,418,145. Other image sizes keep the layer pattern; only the
// feature-map sizes, the flat linear size and the transposed convs' paddings change.

#include <torch/torch.h>

#include <string>
#include <vector>

#include "sim/observation_layout.h"

namespace navrl::nets {

// Feature-map sizes (height, width) after each stride-2 stage of the encoder: conv1, conv2,
// block1, block2, block3. For 270x480: 135x240, 68x120, 34x60, 17x30, 9x15.
std::vector<std::pair<int, int>> encoder_feature_sizes(int height, int width);

struct ResBlockImpl : torch::nn::Module {
  ResBlockImpl(int in, int out);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr};
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, shortcut{nullptr};
};
TORCH_MODULE(ResBlock);

// "vae_encoder/<H>x<W>/latent64": what an ENCODER weights blob is for.
std::string encoder_architecture(int height, int width);

struct VaeEncoderImpl : torch::nn::Module {
  VaeEncoderImpl(int height, int width);
  // x: [N, 1, H, W] normalised depth -> [N, 128] = mu || log sigma^2.
  torch::Tensor forward(const torch::Tensor& x);
  std::string architecture() const { return encoder_architecture(height, width); }
  int height, width, flat_dim;
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  ResBlock block1{nullptr}, block2{nullptr}, block3{nullptr};
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
};
TORCH_MODULE(VaeEncoder);

struct VaeDecoderImpl : torch::nn::Module {
  VaeDecoderImpl(int height, int width);
  // z: [N, 64] -> [N, 1, H, W] in (0, 1).
  torch::Tensor forward(const torch::Tensor& z);
  int height, width, last_h, last_w;
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
  torch::nn::Sequential deconv{nullptr};
};
TORCH_MODULE(VaeDecoder);

struct VaeOutput {
  torch::Tensor reconstruction;  // [N, 1, H, W]
  torch::Tensor mu, log_var;     // [N, 64] each
  torch::Tensor z;               // the sample fed to the decoder
};

struct VaeImpl : torch::nn::Module {
  VaeImpl(int height, int width);
  // sample = false decodes mu (evaluation); true decodes mu + sigma * eps.
  VaeOutput forward(const torch::Tensor& x, bool sample = true);
  // "vae/<H>x<W>/latent64": blobs for another architecture are refused.
  std::string architecture() const;
  VaeEncoder encoder{nullptr};
  VaeDecoder decoder{nullptr};
};
TORCH_MODULE(Vae);

std::int64_t parameter_count(const torch::nn::Module& m);

// While alive and `on`, the calling thread's libtorch ops run in bf16 mixed precision on the
// CPU, as Python's torch.autocast("cpu", torch.bfloat16): convolutions and linear layers
// compute from bf16 copies of their inputs and fp32 weights (oneDNN's AVX512-BF16 kernels,
// fp32 sums), the other ops in their inputs' type; the backward pass returns fp32 gradients to
// the fp32 weights. The VAE keeps its sigmoid, and the caller its loss, in fp32.
class CpuBf16Autocast {
 public:
  explicit CpuBf16Autocast(bool on);
  ~CpuBf16Autocast();
  CpuBf16Autocast(const CpuBf16Autocast&) = delete;
  CpuBf16Autocast& operator=(const CpuBf16Autocast&) = delete;

 private:
  bool on_;
  bool was_enabled_ = false;
  at::ScalarType was_dtype_ = at::kBFloat16;
};

// torch::conv_transpose2d(x, weight, bias, stride, padding, output_padding) (dilation 1, one
// group) computed with a convolution's own kernels: the forward is conv2d's input gradient,
// the backward a conv2d forward (dx) and conv2d's weight gradient (dW). On CPU libtorch 1.13
// runs transposed convolutions through its slow im2col path ("SlowTranspose2d") but
// convolutions and their gradients through oneDNN; the values agree to fp32 rounding
// (tests/common/nets/vae_test.cpp). The decoder uses it for its seven transposed convs. Under
// CpuBf16Autocast it computes in bf16 like conv2d does and returns fp32 weight gradients.
torch::Tensor conv_transpose2d_by_conv(const torch::Tensor& x, const torch::Tensor& weight,
                                       const torch::Tensor& bias, torch::IntArrayRef stride,
                                       torch::IntArrayRef padding,
                                       torch::IntArrayRef output_padding);

}  // namespace navrl::nets
