#pragma once
// Rooflines for `navrl bench nets`: what one core can multiply-add, measured, and what the
// encoder asks of it per image. Torch-free.

#include "nets/folded_encoder.h"

namespace navrl::nets {

struct CorePeak {
  double fp32_gflops = 0;  // 512-bit FMA; 0 where the CPU has no AVX-512F
  double bf16_gflops = 0;  // vdpbf16ps (2 multiply-adds per fp32 lane); 0 without AVX512-BF16
};

// Independent chains of each instruction on the calling thread, so only throughput limits
// them: the fastest of its few-ms bursts in `seconds` per instruction. Pin the thread first for
// a per-core figure.
CorePeak measure_core_peak(double seconds);

// Multiply-adds per image of the mu path: convolutions, shortcuts, fc1 and fc2's mu half (the
// bf16 conv1's zero-weight tap is not counted).
double encoder_multiply_adds(const FoldedEncoder& e);

}  // namespace navrl::nets
