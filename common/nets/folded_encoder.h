#pragma once
// The VAE encoder's weights in inference form, shared by the fast encoder paths
// (encoder_inference.h). Eval-mode BatchNorm is y = scale * x + shift per channel; where a
// BatchNorm directly follows a convolution and nothing else reads that convolution's output
// (bn2 after each block's conv1) it is folded into the convolution: exact up to one fp32
// rounding. bn1 precedes a ReLU and its input also feeds the shortcut, so it stays an affine
// step. Only the mu half of fc2 is kept: the actor does not use log sigma^2. Torch-free.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "nets/encoder_inference.h"
#include "sim/observation_layout.h"

namespace navrl::nets {

struct FoldedConv {
  int out_channels = 0, in_channels = 0, kernel = 0, stride = 1, padding = 0;
  std::vector<float> weight;  // [out][in][kernel][kernel] (torch's OIHW)
  std::vector<float> bias;    // [out]
};

struct FoldedLinear {
  int out_features = 0, in_features = 0;
  std::vector<float> weight;  // [out][in] (torch's layout)
  std::vector<float> bias;    // [out]
};

struct ChannelAffine {
  std::vector<float> scale, shift;  // [channels]
};

// x -> bn1 -> ReLU -> conv1 (bn2 folded) -> ReLU -> conv2, plus shortcut(x).
struct FoldedResBlock {
  ChannelAffine bn1;
  FoldedConv conv1, conv2, shortcut;
};

struct FoldedEncoder {
  int height = 0, width = 0;  // input image [px]
  FoldedConv conv1, conv2;    // conv1 is followed by a ReLU, conv2 is not
  std::array<FoldedResBlock, 3> blocks;
  int final_channels = 0, final_height = 0, final_width = 0;  // block3 output; fc1 flattens it
  FoldedLinear fc1;                                           // in torch's C, H, W flatten order
  FoldedLinear fc2_mu;                                        // fc2's first kLatentDim rows
};

// Reads a VaeEncoder blob (encoder_inference.cpp, needs libtorch); throws BlobError like
// make_torch_encoder.
FoldedEncoder fold_encoder(const std::vector<std::uint8_t>& blob, int height, int width);

// cv::dnn graph on one OpenCV thread: runs on any x86-64 CPU.
std::unique_ptr<EncoderInference> make_opencv_encoder(const FoldedEncoder& weights);

// Direct convolutions with AVX-512 register tiles; only where cpu_has_avx512() is true.
// bf16 = true: bf16 activations and weights with fp32 sums for the convolutions that allow it
// (avx512_encoder.cpp); only where cpu_has_avx512_bf16() is true.
bool cpu_has_avx512();
bool cpu_has_avx512_bf16();
std::unique_ptr<EncoderInference> make_avx512_encoder(const FoldedEncoder& weights,
                                                      bool bf16 = false);

}  // namespace navrl::nets
