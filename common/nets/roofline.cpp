#include "nets/roofline.h"

#include <immintrin.h>

#include <algorithm>
#include <chrono>

namespace navrl::nets {
namespace {

constexpr int kChains = 24;  // enough independent accumulators to hide a 4-6 cycle latency
constexpr long kItersPerCheck = 1 << 20;

using Clock = std::chrono::steady_clock;

// kItersPerCheck rounds of kChains independent instructions on the chains in acc
// ([kChains][16] floats, loaded once and stored back, so only the instructions' throughput
// counts).
__attribute__((target("avx512f"))) void fma_rounds(float* acc) {
  __m512 v[kChains];
  for (int i = 0; i < kChains; ++i) v[i] = _mm512_loadu_ps(acc + 16 * i);
  // v = v / 2 + 1 / 2 converges to 1 and stays there: no overflow, no denormals.
  const __m512 half = _mm512_set1_ps(0.5f);
  for (long k = 0; k < kItersPerCheck; ++k) {
#pragma GCC unroll 32
    for (int i = 0; i < kChains; ++i) v[i] = _mm512_fmadd_ps(half, v[i], half);
  }
  for (int i = 0; i < kChains; ++i) _mm512_storeu_ps(acc + 16 * i, v[i]);
}

__attribute__((target("avx512f,avx512bf16"))) void dpbf16_rounds(float* acc) {
  __m512 v[kChains];
  for (int i = 0; i < kChains; ++i) v[i] = _mm512_loadu_ps(acc + 16 * i);
  // Pairs (1, 1) . (1, -1): each instruction adds 0 per lane.
  const __m512bh a = reinterpret_cast<__m512bh>(_mm512_set1_epi32(0x3F803F80));
  const __m512bh b = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(0xBF803F80)));
  for (long k = 0; k < kItersPerCheck; ++k) {
#pragma GCC unroll 32
    for (int i = 0; i < kChains; ++i) v[i] = _mm512_dpbf16_ps(v[i], a, b);
  }
  for (int i = 0; i < kChains; ++i) _mm512_storeu_ps(acc + 16 * i, v[i]);
}

// GFLOP/s of `rounds` (each instruction `macs` multiply-adds): the fastest of its calls (a few
// ms each) in `seconds`, so that a call the scheduler interrupted does not lower the peak.
double gflops(void (*rounds)(float*), int macs, double seconds) {
  float acc[kChains * 16] = {};
  double best = 0, total = 0;
  while (total < seconds) {
    const auto t0 = Clock::now();
    rounds(acc);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    total += s;
    best = std::max(best, 2.0 * kItersPerCheck * kChains * macs / s / 1e9);
  }
  // Read the chains, so that no compiler drops them as dead: they end at 1 (FMA) or 0 (bf16).
  return acc[0] < 2 ? best : 0;
}

int out_size(int in, const FoldedConv& c) { return (in + 2 * c.padding - c.kernel) / c.stride + 1; }

// Multiply-adds of c on an h x w input; h and w become its output size.
double conv_macs(const FoldedConv& c, int& h, int& w) {
  h = out_size(h, c);
  w = out_size(w, c);
  return static_cast<double>(h) * w * c.out_channels * c.in_channels * c.kernel * c.kernel;
}

}  // namespace

CorePeak measure_core_peak(double seconds) {
  CorePeak p;
  if (!cpu_has_avx512()) return p;
  p.fp32_gflops = gflops(fma_rounds, 16, seconds);
  if (cpu_has_avx512_bf16()) p.bf16_gflops = gflops(dpbf16_rounds, 32, seconds);
  return p;
}

double encoder_multiply_adds(const FoldedEncoder& e) {
  int h = e.height, w = e.width;
  double macs = conv_macs(e.conv1, h, w);
  macs += conv_macs(e.conv2, h, w);
  for (const FoldedResBlock& b : e.blocks) {
    int sh = h, sw = w;
    macs += conv_macs(b.shortcut, sh, sw);
    macs += conv_macs(b.conv1, h, w);
    macs += conv_macs(b.conv2, h, w);
  }
  macs += static_cast<double>(e.fc1.in_features) * e.fc1.out_features;
  macs += static_cast<double>(e.fc2_mu.in_features) * e.fc2_mu.out_features;
  return macs;
}

}  // namespace navrl::nets
