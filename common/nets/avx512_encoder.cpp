// The encoder as direct convolutions on AVX-512 register tiles, one image at a time, into
// buffers allocated once. Why not a library: on one core of the development machine (fp32 FMA
// peak ~230 GFLOP/s, 0.67 GFLOP per 270x480 image) OpenCV's dnn kernels reach ~28% of the peak
// and libtorch's module forward ~45% at batch 1 but ~6% batched (its fresh activations page-fault
// on every call); these kernels reach ~83% (`navrl bench nets`).
//
// Layout: each feature map is one image in HWC order (channels fastest) with a zero border as
// wide as the padding of the convolution that reads it, so the inner loops never test bounds.
// A convolution computes a tile of R consecutive output pixels of one row times NB blocks of
// 16 output channels in R * NB zmm accumulators: for each kernel row and each (kx, ic) of it
// (contiguous in HWC), NB weight vectors are loaded once and used R times against broadcast
// inputs. Sums run in a different order than libtorch's: results agree to fp32 rounding.
//
// The kernels are compiled for AVX-512 by function attribute (the project builds for plain
// x86-64); make_avx512_encoder is only called where the CPU has it.
//
// bf16 variant (make_avx512_encoder(w, true), CPUs with AVX512-BF16): the planes that only
// convolutions read (the image, conv1's output, each block's relu(bn1(x)) and relu(conv1(.)))
// are stored as bf16, and the convolutions reading them use bf16 weights: one vdpbf16ps adds
// the products of two consecutive (kx, ic) pairs into fp32 accumulators, twice the
// multiply-adds of an FMA. conv1 (one input channel, 5 taps per kernel row) pairs neighbouring
// taps and pads each row to 6 with a zero weight. fc1 takes bf16 features and weights the same
// way (half of its 8.8 MB of weights to stream). Sums, biases, the residual stream (conv2 and
// block outputs), BatchNorm, the shortcuts and fc2 stay fp32. Rounding to bf16
// (8-bit mantissa, relative error <= 2^-9 per value) is the only difference from the fp32
// kernels, for finite images: conv1's zero-weight tap multiplies a real pixel, so a NaN or
// infinite pixel spoils one more conv1 output than in fp32 (0 x NaN is NaN). Either way it
// makes mu non-finite, since fc1 mixes every position.
#include <immintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "nets/folded_encoder.h"

#define NAVRL_AVX512 __attribute__((target("avx512f")))
#define NAVRL_AVX512_BF16 __attribute__((target("avx512f,avx512bf16")))

namespace navrl::nets {
namespace {

constexpr int kLanes = 16;  // floats per zmm register

// max(0, v). v goes second because vmaxps returns its second operand when either is NaN, so a
// NaN propagates as in torch::relu. The zero-masked form because GCC 12 warns
// -Wmaybe-uninitialized inside the plain _mm512_max_ps (GCC bug 105593); same instruction.
NAVRL_AVX512 inline __m512 relu16(__m512 v) {
  return _mm512_maskz_max_ps(0xFFFF, _mm512_setzero_ps(), v);
}

// bf16 values are kept as their bit patterns (the upper half of an fp32).
using Bf16 = std::uint16_t;

// fp32 -> bf16, rounded to nearest even as vcvtneps2bf16 does, NaN kept a (quiet) NaN. Scalar,
// for packing weights.
Bf16 to_bf16(float f) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &f, sizeof bits);
  if (std::isnan(f)) return 0x7FC0;
  bits += 0x7FFF + ((bits >> 16) & 1);
  return static_cast<Bf16>(bits >> 16);
}

// 16 lanes of the same, with AVX-512F only, so that fp32 kernels can write bf16 planes. The
// zero-masked forms for the reason given at relu16 (same instructions).
NAVRL_AVX512 inline __m256i to_bf16(__m512 v) {
  constexpr __mmask16 kAll = 0xFFFF;
  const __m512i bits = _mm512_castps_si512(v);
  const __m512i lsb =
      _mm512_and_si512(_mm512_maskz_srli_epi32(kAll, bits, 16), _mm512_set1_epi32(1));
  __m512i r = _mm512_maskz_srli_epi32(
      kAll, _mm512_add_epi32(bits, _mm512_add_epi32(lsb, _mm512_set1_epi32(0x7FFF))), 16);
  r = _mm512_mask_mov_epi32(r, _mm512_cmp_ps_mask(v, v, _CMP_UNORD_Q), _mm512_set1_epi32(0x7FC0));
  return _mm512_maskz_cvtepi32_epi16(kAll, r);
}

// 16 output values into a plane of either element type.
NAVRL_AVX512 inline void store16(float* dst, __m512 v) { _mm512_storeu_ps(dst, v); }
NAVRL_AVX512 inline void store16(Bf16* dst, __m512 v) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst), to_bf16(v));
}

// The same with vcvtneps2bf16, for kernels compiled for AVX512-BF16.
NAVRL_AVX512_BF16 inline void store16_bf16(float* dst, __m512 v) { _mm512_storeu_ps(dst, v); }
NAVRL_AVX512_BF16 inline void store16_bf16(Bf16* dst, __m512 v) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst),
                      reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(v)));
}

// n floats to bf16 with vcvtneps2bf16 (the scalar to_bf16 for a tail of fewer than 16).
NAVRL_AVX512_BF16 void to_bf16_row(const float* src, int n, Bf16* dst) {
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) store16_bf16(dst + i, _mm512_loadu_ps(src + i));
  for (; i < n; ++i) dst[i] = to_bf16(src[i]);
}

template <typename T>
struct FreeDeleter {
  void operator()(T* p) const { std::free(p); }
};
template <typename T>
using BufferOf = std::unique_ptr<T[], FreeDeleter<T>>;
using Buffer = BufferOf<float>;

// Zero-filled, 64-byte aligned (one cache line, one zmm).
template <typename T = float>
BufferOf<T> make_buffer(std::size_t count) {
  const std::size_t bytes = (count * sizeof(T) + 63) / 64 * 64;
  void* p = std::aligned_alloc(64, std::max<std::size_t>(bytes, 64));
  if (p == nullptr) throw std::bad_alloc();
  std::memset(p, 0, std::max<std::size_t>(bytes, 64));
  return BufferOf<T>(static_cast<T*>(p));
}

// One image's feature map, HWC, with a zero border of `pad` pixels on every side; elements
// fp32 or bf16.
template <typename T>
class PlaneOf {
 public:
  PlaneOf() = default;
  PlaneOf(int h, int w, int c, int pad)
      : h_(h),
        w_(w),
        c_(c),
        pad_(pad),
        data_(make_buffer<T>(static_cast<std::size_t>(h + 2 * pad) * (w + 2 * pad) * c)) {}
  // Pixel (y, x); -pad <= y < h + pad and -pad <= x < w + pad reach the border.
  T* at(int y, int x) const {
    return data_.get() + (static_cast<std::ptrdiff_t>(y + pad_) * (w_ + 2 * pad_) + x + pad_) * c_;
  }
  std::ptrdiff_t row_stride() const { return static_cast<std::ptrdiff_t>(w_ + 2 * pad_) * c_; }
  int h() const { return h_; }
  int w() const { return w_; }
  int c() const { return c_; }
  int pad() const { return pad_; }

 private:
  int h_ = 0, w_ = 0, c_ = 0, pad_ = 0;
  BufferOf<T> data_;
};
using Plane = PlaneOf<float>;

// ---------------------------------------------------------------------------------------------
// Convolution.

// A tile's accumulators start at the bias, plus what out holds when accumulating (the
// residual; fp32 outputs only). Shared by the fp32 and bf16 tiles.
template <int R, int NB, typename Out>
NAVRL_AVX512 __attribute__((always_inline)) inline void start_tile(__m512 (&acc)[R][NB],
                                                                   const float* bias, Out* out,
                                                                   int out_px, bool accumulate) {
#pragma GCC unroll 16
  for (int j = 0; j < NB; ++j) {
    const __m512 b = _mm512_load_ps(bias + j * kLanes);
#pragma GCC unroll 16
    for (int r = 0; r < R; ++r) {
      if constexpr (std::is_same_v<Out, float>) {
        acc[r][j] =
            accumulate ? _mm512_add_ps(b, _mm512_loadu_ps(out + r * out_px + j * kLanes)) : b;
      } else {
        acc[r][j] = b;
      }
    }
  }
}

// Output pixels [ox, ox + R) of one row, output channels [16 g NB, 16 (g + 1) NB).
//   in: input pixel (oy s - p, ox s - p); row_stride and px_step = s * C in floats
//   kc = K * C: one kernel row's (kx, ic) pairs, contiguous in both input and weights
//   w: this channel group's weights [K][K * C][NB * 16]; bias: [NB * 16]
//   out: output pixel (oy, ox) at this group's first channel; out_px = output channels
//   accumulate adds what out already holds (the residual; fp32 outputs only); relu clamps the
//   result at 0.
template <int R, int NB, typename Out>
NAVRL_AVX512 void conv_tile(const float* in, std::ptrdiff_t row_stride, int px_step, int kc, int k,
                            const float* w, const float* bias, Out* out, int out_px,
                            bool accumulate, bool relu) {
  __m512 acc[R][NB];
  start_tile<R, NB>(acc, bias, out, out_px, accumulate);
  for (int ky = 0; ky < k; ++ky) {
    const float* row = in + ky * row_stride;
    const float* wrow = w + static_cast<std::ptrdiff_t>(ky) * kc * NB * kLanes;
    for (int q = 0; q < kc; ++q) {
      __m512 wv[NB];
#pragma GCC unroll 16
      for (int j = 0; j < NB; ++j) wv[j] = _mm512_load_ps(wrow + (q * NB + j) * kLanes);
#pragma GCC unroll 16
      for (int r = 0; r < R; ++r) {
        const __m512 x = _mm512_set1_ps(row[r * px_step + q]);
#pragma GCC unroll 16
        for (int j = 0; j < NB; ++j) acc[r][j] = _mm512_fmadd_ps(x, wv[j], acc[r][j]);
      }
    }
  }
#pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 16
    for (int j = 0; j < NB; ++j) {
      store16(out + r * out_px + j * kLanes, relu ? relu16(acc[r][j]) : acc[r][j]);
    }
  }
}

// The same tile on a bf16 input plane with bf16 weights: each step takes the pair (q, q + 1)
// of a kernel row's (kx, ic) values, broadcasts it as one 32-bit word and adds both products
// per lane with vdpbf16ps.
//   kc: the row's K * C pairs rounded up to even; an odd K * C (conv1: C = 1, K = 5) reads one
//   value past the row's last tap, whose weight is 0 (the plane's border covers the read)
//   w: [K][kc / 2][NB * 16][2] bf16: the pair's two weights of each output channel side by side
template <int R, int NB, typename Out>
NAVRL_AVX512_BF16 void conv_tile_bf16(const Bf16* in, std::ptrdiff_t row_stride, int px_step,
                                      int kc, int k, const Bf16* w, const float* bias, Out* out,
                                      int out_px, bool accumulate, bool relu) {
  __m512 acc[R][NB];
  start_tile<R, NB>(acc, bias, out, out_px, accumulate);
  for (int ky = 0; ky < k; ++ky) {
    const Bf16* row = in + ky * row_stride;
    const Bf16* wrow = w + static_cast<std::ptrdiff_t>(ky) * kc * NB * kLanes;
    for (int q = 0; q < kc; q += 2) {
      __m512bh wv[NB];
#pragma GCC unroll 16
      for (int j = 0; j < NB; ++j) {
        wv[j] = reinterpret_cast<const __m512bh*>(wrow + (q * NB + 2 * j) * kLanes)[0];
      }
#pragma GCC unroll 16
      for (int r = 0; r < R; ++r) {
        std::int32_t pair = 0;
        std::memcpy(&pair, row + r * px_step + q, sizeof pair);
        const __m512bh x = reinterpret_cast<__m512bh>(_mm512_set1_epi32(pair));
#pragma GCC unroll 16
        for (int j = 0; j < NB; ++j) acc[r][j] = _mm512_dpbf16_ps(acc[r][j], x, wv[j]);
      }
    }
  }
#pragma GCC unroll 16
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 16
    for (int j = 0; j < NB; ++j) {
      store16_bf16(out + r * out_px + j * kLanes, relu ? relu16(acc[r][j]) : acc[r][j]);
    }
  }
}

template <typename In, typename Out>
using ConvTile = void (*)(const In*, std::ptrdiff_t, int, int, int, const In*, const float*, Out*,
                          int, bool, bool);

// Tiles of 1..kMaxR pixels: R * NB accumulators + NB weights + 1 broadcast fit the 32 zmm.
template <int NB>
constexpr int kMaxR = NB == 2 ? 12 : 6;

// The tile of R pixels for an input element type: fp32 FMA or bf16 dot products.
template <int R, int NB, typename In, typename Out>
constexpr ConvTile<In, Out> tile() {
  if constexpr (std::is_same_v<In, Bf16>) {
    return &conv_tile_bf16<R, NB, Out>;
  } else {
    return &conv_tile<R, NB, Out>;
  }
}

template <int NB, typename In, typename Out, int... I>
constexpr std::array<ConvTile<In, Out>, sizeof...(I) + 1> make_tiles(
    std::integer_sequence<int, I...>) {
  return {nullptr, tile<I + 1, NB, In, Out>()...};
}
template <int NB, typename In, typename Out>
constexpr auto kTiles = make_tiles<NB, In, Out>(std::make_integer_sequence<int, kMaxR<NB>>{});

struct PackedConv {
  int out = 0, in = 0, k = 0, stride = 1, pad = 0;
  int kc = 0;                  // values per kernel row: K * C, rounded up to even for bf16
  int nb = 0;                  // zmm blocks of output channels per group: 2 (32 channels) or 4 (64)
  Buffer w, b;                 // fp32 w: [group][K][K][C][nb * 16], b: [out]
  BufferOf<Bf16> w16;          // bf16 w: [group][K][kc / 2][nb * 16][2] (bf16 packing only)
  std::size_t group_size = 0;  // weights per group
  const float* weights(float) const { return w.get(); }
  const Bf16* weights(Bf16) const { return w16.get(); }
};

// bf16 = true packs the weights for conv_tile_bf16 (the input plane must then be bf16).
PackedConv pack(const FoldedConv& c, bool bf16 = false) {
  PackedConv p;
  p.out = c.out_channels;
  p.in = c.in_channels;
  p.k = c.kernel;
  p.stride = c.stride;
  p.pad = c.padding;
  if (p.out % (2 * kLanes) != 0) {
    throw std::invalid_argument("avx512 encoder: " + std::to_string(p.out) +
                                " output channels, need a multiple of 32");
  }
  // A bf16 kernel row with an odd number of values gets a zero weight at its end.
  p.kc = p.k * p.in;
  if (bf16) p.kc += p.kc % 2;
  p.nb = p.out % (4 * kLanes) == 0 ? 4 : 2;
  const int width = p.nb * kLanes;
  p.group_size = static_cast<std::size_t>(p.k) * p.kc * width;
  const std::size_t groups = p.out / width;
  if (bf16) {
    p.w16 = make_buffer<Bf16>(p.group_size * groups);
  } else {
    p.w = make_buffer(p.group_size * groups);
  }
  p.b = make_buffer(p.out);
  for (int o = 0; o < p.out; ++o) {
    p.b[o] = c.bias[o];
    const std::size_t group = (o / width) * p.group_size;
    for (int ic = 0; ic < p.in; ++ic) {
      for (int ky = 0; ky < p.k; ++ky) {
        for (int kx = 0; kx < p.k; ++kx) {
          const std::size_t q = static_cast<std::size_t>(ky) * p.kc + kx * p.in + ic;
          const float v = c.weight[((o * p.in + ic) * p.k + ky) * p.k + kx];
          if (bf16) {
            p.w16[group + ((q / 2) * width + o % width) * 2 + q % 2] = to_bf16(v);
          } else {
            p.w[group + q * width + o % width] = v;
          }
        }
      }
    }
  }
  return p;
}

template <int NB, typename In, typename Out>
void conv_rows(const PackedConv& c, const PlaneOf<In>& in, const PlaneOf<Out>& out, bool accumulate,
               bool relu) {
  constexpr int R = kMaxR<NB>;
  constexpr auto full = tile<R, NB, In, Out>();
  const int px_step = c.stride * in.c();
  const In* weights = c.weights(In{});
  for (int oy = 0; oy < out.h(); ++oy) {
    const In* in_row = in.at(oy * c.stride - c.pad, -c.pad);
    for (int g = 0; g < c.out / (NB * kLanes); ++g) {
      const In* w = weights + g * c.group_size;
      const float* b = c.b.get() + g * NB * kLanes;
      Out* out_row = out.at(oy, 0) + g * NB * kLanes;
      int ox = 0;
      for (; ox + R <= out.w(); ox += R) {
        full(in_row + ox * px_step, in.row_stride(), px_step, c.kc, c.k, w, b, out_row + ox * c.out,
             c.out, accumulate, relu);
      }
      if (ox < out.w()) {
        kTiles<NB, In, Out>[out.w() - ox](in_row + ox * px_step, in.row_stride(), px_step, c.kc,
                                          c.k, w, b, out_row + ox * c.out, c.out, accumulate, relu);
      }
    }
  }
}

// out (= or +=) conv(in), optionally ReLU'd. in's border must be at least c.pad wide (one
// pixel more where a bf16 kernel row is padded to even, checked); a bf16 input needs c packed
// for bf16.
template <typename In, typename Out>
void conv(const PackedConv& c, const PlaneOf<In>& in, const PlaneOf<Out>& out, bool accumulate,
          bool relu) {
  if (c.weights(In{}) == nullptr) {
    throw std::logic_error("avx512 encoder: convolution packed for another input type");
  }
  // The last output pixel's reads, in elements from its row's x = 0 and in rows, must stay
  // inside the plane's border (the rounding slack of the allocation would hide a miss).
  const int last_read = ((out.w() - 1) * c.stride - c.pad) * in.c() + c.kc - 1;
  const int last_row = (out.h() - 1) * c.stride - c.pad + c.k - 1;
  if (c.pad > in.pad() || last_read >= (in.w() + in.pad()) * in.c() ||
      last_row >= in.h() + in.pad()) {
    throw std::logic_error("avx512 encoder: a convolution reads past its input plane's border");
  }
  if (c.nb == 4) {
    conv_rows<4>(c, in, out, accumulate, relu);
  } else {
    conv_rows<2>(c, in, out, accumulate, relu);
  }
}

// out = max(0, scale * in + shift) per channel, interior pixels only (borders stay zero).
template <typename Out>
NAVRL_AVX512 void affine_relu(const ChannelAffine& a, const Plane& in, const PlaneOf<Out>& out) {
  const int c = in.c();
  for (int y = 0; y < in.h(); ++y) {
    const float* src = in.at(y, 0);
    Out* dst = out.at(y, 0);
    for (int x = 0; x < in.w(); ++x) {
      for (int ch = 0; ch < c; ch += kLanes) {
        const __m512 v =
            _mm512_fmadd_ps(_mm512_loadu_ps(src + x * c + ch), _mm512_loadu_ps(a.scale.data() + ch),
                            _mm512_loadu_ps(a.shift.data() + ch));
        store16(dst + x * c + ch, relu16(v));
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Linear layers over up to kFcImages images at once, so that fc1's weights (8.8 MB at 270x480)
// are streamed from memory once per group instead of once per image.

constexpr int kFcImages = 3;

struct PackedLinear {
  int out = 0, in = 0;
  Buffer w, b;         // w: [in][out] (one row of output vectors per input), b: [out]
  BufferOf<Bf16> w16;  // bf16 w: [in / 2][out][2], the weights of inputs (2i, 2i + 1) side by side
};

// `to_torch_index` maps our input order to torch's (fc1: HWC here, CHW in torch's flatten).
// bf16 = true packs for bf16 inputs (an even number of them).
template <typename Map>
PackedLinear pack(const FoldedLinear& l, Map to_torch_index, bool bf16 = false) {
  PackedLinear p;
  p.out = l.out_features;
  p.in = l.in_features;
  if (p.out % kLanes != 0) {
    throw std::invalid_argument("avx512 encoder: linear layer with " + std::to_string(p.out) +
                                " outputs, need a multiple of 16");
  }
  if (bf16 && p.in % 2 != 0) {
    throw std::invalid_argument("avx512 encoder: a bf16 linear layer needs an even number of " +
                                std::string("inputs, got ") + std::to_string(p.in));
  }
  const std::size_t count = static_cast<std::size_t>(p.in) * p.out;
  if (bf16) {
    p.w16 = make_buffer<Bf16>(count);
  } else {
    p.w = make_buffer(count);
  }
  p.b = make_buffer(p.out);
  for (int o = 0; o < p.out; ++o) {
    p.b[o] = l.bias[o];
    for (int i = 0; i < p.in; ++i) {
      const float v = l.weight[static_cast<std::size_t>(o) * p.in + to_torch_index(i)];
      if (bf16) {
        p.w16[(static_cast<std::size_t>(i / 2) * p.out + o) * 2 + i % 2] = to_bf16(v);
      } else {
        p.w[static_cast<std::size_t>(i) * p.out + o] = v;
      }
    }
  }
  return p;
}

// A linear tile's accumulators start at the bias and end in y, ReLU'd if asked. Shared by the
// fp32 and bf16 tiles.
template <int NI, int NV>
NAVRL_AVX512 __attribute__((always_inline)) inline void start_linear(__m512 (&acc)[NI][NV],
                                                                     const PackedLinear& l) {
#pragma GCC unroll 16
  for (int j = 0; j < NV; ++j) {
#pragma GCC unroll 16
    for (int n = 0; n < NI; ++n) acc[n][j] = _mm512_load_ps(l.b.get() + j * kLanes);
  }
}
template <int NI, int NV>
NAVRL_AVX512 __attribute__((always_inline)) inline void store_linear(const __m512 (&acc)[NI][NV],
                                                                     float* const* y, bool relu) {
#pragma GCC unroll 16
  for (int n = 0; n < NI; ++n) {
#pragma GCC unroll 16
    for (int j = 0; j < NV; ++j) {
      _mm512_storeu_ps(y[n] + j * kLanes, relu ? relu16(acc[n][j]) : acc[n][j]);
    }
  }
}

// y[n] = relu?(W x[n] + b) for NI images; NV = out / 16 (fc1: 8, fc2: 4).
template <int NI, int NV>
NAVRL_AVX512 void linear_tile(const PackedLinear& l, const float* const* x, float* const* y,
                              bool relu) {
  __m512 acc[NI][NV];
  start_linear<NI, NV>(acc, l);
  const float* w = l.w.get();
  for (int i = 0; i < l.in; ++i, w += NV * kLanes) {
    __m512 xv[NI];
#pragma GCC unroll 16
    for (int n = 0; n < NI; ++n) xv[n] = _mm512_set1_ps(x[n][i]);
#pragma GCC unroll 16
    for (int j = 0; j < NV; ++j) {
      const __m512 wv = _mm512_load_ps(w + j * kLanes);
#pragma GCC unroll 16
      for (int n = 0; n < NI; ++n) acc[n][j] = _mm512_fmadd_ps(xv[n], wv, acc[n][j]);
    }
  }
  store_linear<NI, NV>(acc, y, relu);
}

// The same on bf16 inputs with bf16 weights: one vdpbf16ps per input pair and 16 outputs.
template <int NI, int NV>
NAVRL_AVX512_BF16 void linear_tile(const PackedLinear& l, const Bf16* const* x, float* const* y,
                                   bool relu) {
  __m512 acc[NI][NV];
  start_linear<NI, NV>(acc, l);
  const Bf16* w = l.w16.get();
  for (int i = 0; i < l.in; i += 2, w += NV * kLanes * 2) {
    __m512bh xv[NI];
#pragma GCC unroll 16
    for (int n = 0; n < NI; ++n) {
      std::int32_t pair = 0;
      std::memcpy(&pair, x[n] + i, sizeof pair);
      xv[n] = reinterpret_cast<__m512bh>(_mm512_set1_epi32(pair));
    }
#pragma GCC unroll 16
    for (int j = 0; j < NV; ++j) {
      const __m512bh wv = reinterpret_cast<const __m512bh*>(w + j * kLanes * 2)[0];
#pragma GCC unroll 16
      for (int n = 0; n < NI; ++n) acc[n][j] = _mm512_dpbf16_ps(acc[n][j], xv[n], wv);
    }
  }
  store_linear<NI, NV>(acc, y, relu);
}

// In: float, or Bf16 for a layer packed for bf16.
template <int NV, typename In>
void linear_nv(const PackedLinear& l, int images, const In* const* x, float* const* y, bool relu) {
  switch (images) {
    case 1:
      return linear_tile<1, NV>(l, x, y, relu);
    case 2:
      return linear_tile<2, NV>(l, x, y, relu);
    default:
      return linear_tile<kFcImages, NV>(l, x, y, relu);
  }
}

template <typename In>
void linear(const PackedLinear& l, int images, const In* const* x, float* const* y, bool relu) {
  if ((std::is_same_v<In, Bf16> ? l.w16.get() == nullptr : l.w.get() == nullptr)) {
    throw std::logic_error("avx512 encoder: linear layer packed for another input type");
  }
  switch (l.out / kLanes) {
    case 8:
      return linear_nv<8>(l, images, x, y, relu);
    case 4:
      return linear_nv<4>(l, images, x, y, relu);
    default:
      throw std::invalid_argument("avx512 encoder: linear layer with " + std::to_string(l.out) +
                                  " outputs, need 64 or 128");
  }
}

// ---------------------------------------------------------------------------------------------

// Act: the element type of the planes only convolutions read (fp32, or bf16).
template <typename Act>
struct Block {
  ChannelAffine bn1;
  PackedConv conv1, conv2, shortcut;
  PlaneOf<Act> activated, hidden;  // relu(bn1(x)), relu(conv1(.))
  Plane out;                       // shortcut(x) + conv2(hidden)
};

// Owns its scratch planes: one instance per thread. Act = Bf16 is the bf16 variant (file
// comment); its convolutions reading Act planes are packed for bf16.
template <typename Act>
class Avx512Encoder final : public EncoderInference {
 public:
  static constexpr bool kBf16 = std::is_same_v<Act, Bf16>;

  explicit Avx512Encoder(const FoldedEncoder& f) : height_(f.height), width_(f.width) {
    conv1_ = pack(f.conv1, kBf16);
    conv2_ = pack(f.conv2, kBf16);
    // Each plane's border is the padding of the convolution that reads it, one pixel wider on
    // the image when a bf16 conv1 reads one value past its kernel rows (conv_tile_bf16).
    image_ =
        PlaneOf<Act>(height_, width_, 1, conv1_.pad + (conv1_.kc > conv1_.k * conv1_.in ? 1 : 0));
    int h = out_size(height_, conv1_), w = out_size(width_, conv1_);
    c1_ = PlaneOf<Act>(h, w, conv1_.out, conv2_.pad);
    h = out_size(h, conv2_);
    w = out_size(w, conv2_);
    c2_ = Plane(h, w, conv2_.out, 0);
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
      const FoldedResBlock& fb = f.blocks[i];
      Block<Act>& b = blocks_[i];
      b.bn1 = fb.bn1;
      b.conv1 = pack(fb.conv1, kBf16);
      b.conv2 = pack(fb.conv2, kBf16);
      b.shortcut = pack(fb.shortcut);
      b.activated = PlaneOf<Act>(h, w, b.conv1.in, b.conv1.pad);
      h = out_size(h, b.conv1);
      w = out_size(w, b.conv1);
      b.hidden = PlaneOf<Act>(h, w, b.conv1.out, b.conv2.pad);
      b.out = Plane(h, w, b.conv2.out, 0);
    }
    if (h != f.final_height || w != f.final_width || blocks_.back().out.c() != f.final_channels ||
        f.fc1.in_features != h * w * f.final_channels) {
      throw std::invalid_argument("avx512 encoder: fc1 does not match the last feature map");
    }
    // Our flatten order is (y, x, c); torch's is (c, y, x).
    const int c = f.final_channels, hw = h * w;
    fc1_ = pack(
        f.fc1, [c, hw](int i) { return (i % c) * hw + i / c; }, kBf16);
    fc2_ = pack(f.fc2_mu, [](int i) { return i; });
    if (fc2_.out != kLatentDim || fc2_.in != fc1_.out) {
      throw std::invalid_argument("avx512 encoder: fc2 is not fc1.out -> 64");
    }
    features_ = make_buffer<Act>(static_cast<std::size_t>(kFcImages) * fc1_.in);
    hidden_ = make_buffer(static_cast<std::size_t>(kFcImages) * fc1_.out);
    for (int n = 0; n < kFcImages; ++n) {
      features_ptr_[n] = features_.get() + static_cast<std::size_t>(n) * fc1_.in;
      hidden_ptr_[n] = hidden_.get() + static_cast<std::size_t>(n) * fc1_.out;
    }
  }

  void mu(const float* depth, int batch, float* mu) override {
    const std::size_t pixels = static_cast<std::size_t>(height_) * width_;
    for (int first = 0; first < batch; first += kFcImages) {
      const int n = std::min(kFcImages, batch - first);
      float* out[kFcImages];
      for (int i = 0; i < n; ++i) {
        convolutions(depth + (first + i) * pixels, features_ptr_[i]);
        out[i] = mu + static_cast<std::size_t>(first + i) * kLatentDim;
      }
      linear(fc1_, n, features_ptr_, hidden_ptr_, /*relu=*/true);
      linear(fc2_, n, hidden_ptr_, out, /*relu=*/false);
    }
  }

  const char* name() const override { return kBf16 ? "avx512_bf16" : "avx512_direct"; }
  int height() const override { return height_; }
  int width() const override { return width_; }

 private:
  static int out_size(int in, const PackedConv& c) { return (in + 2 * c.pad - c.k) / c.stride + 1; }

  // One image through conv1 ... relu(block3) into `features` (HWC flattened).
  void convolutions(const float* depth, Act* features) {
    for (int y = 0; y < height_; ++y) {
      const float* row = depth + static_cast<std::size_t>(y) * width_;
      if constexpr (kBf16) {
        to_bf16_row(row, width_, image_.at(y, 0));
      } else {
        std::memcpy(image_.at(y, 0), row, width_ * sizeof(float));
      }
    }
    conv(conv1_, image_, c1_, false, /*relu=*/true);
    conv(conv2_, c1_, c2_, false, false);
    const Plane* x = &c2_;
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
      Block<Act>& b = blocks_[i];
      const bool last = i + 1 == blocks_.size();  // the encoder's ReLU before flatten
      affine_relu(b.bn1, *x, b.activated);
      conv(b.conv1, b.activated, b.hidden, false, /*relu=*/true);
      conv(b.shortcut, *x, b.out, false, false);
      conv(b.conv2, b.hidden, b.out, /*accumulate=*/true, /*relu=*/last);
      x = &b.out;
    }
    if constexpr (kBf16) {
      to_bf16_row(x->at(0, 0), fc1_.in, features);
    } else {
      std::memcpy(features, x->at(0, 0), static_cast<std::size_t>(fc1_.in) * sizeof(float));
    }
  }

  int height_, width_;
  PackedConv conv1_, conv2_;
  std::array<Block<Act>, 3> blocks_;
  PackedLinear fc1_, fc2_;
  PlaneOf<Act> image_;
  PlaneOf<Act> c1_;
  Plane c2_;
  BufferOf<Act> features_;  // [kFcImages][fc1 in]
  Buffer hidden_;           // [kFcImages][fc1 out]
  Act* features_ptr_[kFcImages] = {};
  float* hidden_ptr_[kFcImages] = {};
};

}  // namespace

bool cpu_has_avx512() { return __builtin_cpu_supports("avx512f"); }

bool cpu_has_avx512_bf16() { return cpu_has_avx512() && __builtin_cpu_supports("avx512bf16"); }

std::unique_ptr<EncoderInference> make_avx512_encoder(const FoldedEncoder& weights, bool bf16) {
  if (!cpu_has_avx512()) throw std::runtime_error("avx512 encoder: this CPU has no AVX-512F");
  if (!bf16) return std::make_unique<Avx512Encoder<float>>(weights);
  if (!cpu_has_avx512_bf16()) {
    throw std::runtime_error("avx512 encoder: bf16 asked for, but this CPU has no AVX512-BF16");
  }
  return std::make_unique<Avx512Encoder<Bf16>>(weights);
}

}  // namespace navrl::nets
