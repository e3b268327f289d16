// The encoder as direct convolutions on AVX-512 register tiles, one image at a time, into
// buffers allocated once. Why not a library: on one core of the development machine (fp32 FMA
// peak ~230 GFLOP/s, 0.67 GFLOP per 270x480 image) OpenCV's dnn kernels reach ~28% of the peak
// and libtorch's module forward ~45% at batch 1 but ~6% batched (its fresh activations page-fault
// on every call); these kernels reach ~83% (encoder_speed_main.cpp).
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
#include <immintrin.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>

#include "nets/folded_encoder.h"

#define NAVRL_AVX512 __attribute__((target("avx512f")))

namespace navrl::nets {
namespace {

constexpr int kLanes = 16;  // floats per zmm register

// max(0, v). v goes second because vmaxps returns its second operand when either is NaN, so a
// NaN propagates as in torch::relu. The zero-masked form because GCC 12 warns
// -Wmaybe-uninitialized inside the plain _mm512_max_ps (GCC bug 105593); same instruction.
NAVRL_AVX512 inline __m512 relu16(__m512 v) {
  return _mm512_maskz_max_ps(0xFFFF, _mm512_setzero_ps(), v);
}

struct FreeDeleter {
  void operator()(float* p) const { std::free(p); }
};
using Buffer = std::unique_ptr<float[], FreeDeleter>;

// Zero-filled, 64-byte aligned (one cache line, one zmm).
Buffer make_buffer(std::size_t floats) {
  const std::size_t bytes = (floats * sizeof(float) + 63) / 64 * 64;
  void* p = std::aligned_alloc(64, std::max<std::size_t>(bytes, 64));
  if (p == nullptr) throw std::bad_alloc();
  std::memset(p, 0, std::max<std::size_t>(bytes, 64));
  return Buffer(static_cast<float*>(p));
}

// One image's feature map, HWC, with a zero border of `pad` pixels on every side.
class Plane {
 public:
  Plane() = default;
  Plane(int h, int w, int c, int pad)
      : h_(h),
        w_(w),
        c_(c),
        pad_(pad),
        data_(make_buffer(static_cast<std::size_t>(h + 2 * pad) * (w + 2 * pad) * c)) {}
  // Pixel (y, x); -pad <= y < h + pad and -pad <= x < w + pad reach the border.
  float* at(int y, int x) const {
    return data_.get() + (static_cast<std::ptrdiff_t>(y + pad_) * (w_ + 2 * pad_) + x + pad_) * c_;
  }
  std::ptrdiff_t row_stride() const { return static_cast<std::ptrdiff_t>(w_ + 2 * pad_) * c_; }
  int h() const { return h_; }
  int w() const { return w_; }
  int c() const { return c_; }

 private:
  int h_ = 0, w_ = 0, c_ = 0, pad_ = 0;
  Buffer data_;
};

// ---------------------------------------------------------------------------------------------
// Convolution.

// Output pixels [ox, ox + R) of one row, output channels [16 g NB, 16 (g + 1) NB).
//   in: input pixel (oy s - p, ox s - p); row_stride and px_step = s * C in floats
//   kc = K * C: one kernel row's (kx, ic) pairs, contiguous in both input and weights
//   w: this channel group's weights [K][K * C][NB * 16]; bias: [NB * 16]
//   out: output pixel (oy, ox) at this group's first channel; out_px = output channels
//   accumulate adds what out already holds (the residual); relu clamps the result at 0.
template <int R, int NB>
NAVRL_AVX512 void conv_tile(const float* in, std::ptrdiff_t row_stride, int px_step, int kc, int k,
                            const float* w, const float* bias, float* out, int out_px,
                            bool accumulate, bool relu) {
  __m512 acc[R][NB];
#pragma GCC unroll 16
  for (int j = 0; j < NB; ++j) {
    const __m512 b = _mm512_load_ps(bias + j * kLanes);
#pragma GCC unroll 16
    for (int r = 0; r < R; ++r) {
      acc[r][j] = accumulate ? _mm512_add_ps(b, _mm512_loadu_ps(out + r * out_px + j * kLanes)) : b;
    }
  }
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
      _mm512_storeu_ps(out + r * out_px + j * kLanes, relu ? relu16(acc[r][j]) : acc[r][j]);
    }
  }
}

using ConvTile = void (*)(const float*, std::ptrdiff_t, int, int, int, const float*, const float*,
                          float*, int, bool, bool);

// Tiles of 1..kMaxR pixels: R * NB accumulators + NB weights + 1 broadcast fit the 32 zmm.
template <int NB>
constexpr int kMaxR = NB == 2 ? 12 : 6;

template <int NB, int... I>
constexpr std::array<ConvTile, sizeof...(I) + 1> make_tiles(std::integer_sequence<int, I...>) {
  return {nullptr, &conv_tile<I + 1, NB>...};
}
template <int NB>
constexpr auto kTiles = make_tiles<NB>(std::make_integer_sequence<int, kMaxR<NB>>{});

struct PackedConv {
  int out = 0, in = 0, k = 0, stride = 1, pad = 0;
  int nb = 0;                  // zmm blocks of output channels per group: 2 (32 channels) or 4 (64)
  Buffer w, b;                 // w: [group][K][K][C][nb * 16], b: [out]
  std::size_t group_size = 0;  // floats of w per group
};

PackedConv pack(const FoldedConv& c) {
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
  p.nb = p.out % (4 * kLanes) == 0 ? 4 : 2;
  const int width = p.nb * kLanes;
  p.group_size = static_cast<std::size_t>(p.k) * p.k * p.in * width;
  p.w = make_buffer(p.group_size * (p.out / width));
  p.b = make_buffer(p.out);
  for (int o = 0; o < p.out; ++o) {
    p.b[o] = c.bias[o];
    float* group = p.w.get() + (o / width) * p.group_size;
    for (int ic = 0; ic < p.in; ++ic) {
      for (int ky = 0; ky < p.k; ++ky) {
        for (int kx = 0; kx < p.k; ++kx) {
          const std::size_t q = (static_cast<std::size_t>(ky) * p.k + kx) * p.in + ic;
          group[q * width + o % width] = c.weight[((o * p.in + ic) * p.k + ky) * p.k + kx];
        }
      }
    }
  }
  return p;
}

template <int NB>
void conv_rows(const PackedConv& c, const Plane& in, const Plane& out, bool accumulate, bool relu) {
  constexpr int R = kMaxR<NB>;
  const int kc = c.k * in.c(), px_step = c.stride * in.c();
  for (int oy = 0; oy < out.h(); ++oy) {
    const float* in_row = in.at(oy * c.stride - c.pad, -c.pad);
    for (int g = 0; g < c.out / (NB * kLanes); ++g) {
      const float* w = c.w.get() + g * c.group_size;
      const float* b = c.b.get() + g * NB * kLanes;
      float* out_row = out.at(oy, 0) + g * NB * kLanes;
      int ox = 0;
      for (; ox + R <= out.w(); ox += R) {
        conv_tile<R, NB>(in_row + ox * px_step, in.row_stride(), px_step, kc, c.k, w, b,
                         out_row + ox * c.out, c.out, accumulate, relu);
      }
      if (ox < out.w()) {
        kTiles<NB>[out.w() - ox](in_row + ox * px_step, in.row_stride(), px_step, kc, c.k, w, b,
                                 out_row + ox * c.out, c.out, accumulate, relu);
      }
    }
  }
}

// out (= or +=) conv(in), optionally ReLU'd. in's border must be at least c.pad wide.
void conv(const PackedConv& c, const Plane& in, const Plane& out, bool accumulate, bool relu) {
  if (c.nb == 4) {
    conv_rows<4>(c, in, out, accumulate, relu);
  } else {
    conv_rows<2>(c, in, out, accumulate, relu);
  }
}

// out = max(0, scale * in + shift) per channel, interior pixels only (borders stay zero).
NAVRL_AVX512 void affine_relu(const ChannelAffine& a, const Plane& in, const Plane& out) {
  const int c = in.c();
  for (int y = 0; y < in.h(); ++y) {
    const float* src = in.at(y, 0);
    float* dst = out.at(y, 0);
    for (int x = 0; x < in.w(); ++x) {
      for (int ch = 0; ch < c; ch += kLanes) {
        const __m512 v =
            _mm512_fmadd_ps(_mm512_loadu_ps(src + x * c + ch), _mm512_loadu_ps(a.scale.data() + ch),
                            _mm512_loadu_ps(a.shift.data() + ch));
        _mm512_storeu_ps(dst + x * c + ch, relu16(v));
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
  Buffer w, b;  // w: [in][out] (one row of output vectors per input), b: [out]
};

// `to_torch_index` maps our input order to torch's (fc1: HWC here, CHW in torch's flatten).
template <typename Map>
PackedLinear pack(const FoldedLinear& l, Map to_torch_index) {
  PackedLinear p;
  p.out = l.out_features;
  p.in = l.in_features;
  if (p.out % kLanes != 0) {
    throw std::invalid_argument("avx512 encoder: linear layer with " + std::to_string(p.out) +
                                " outputs, need a multiple of 16");
  }
  p.w = make_buffer(static_cast<std::size_t>(p.in) * p.out);
  p.b = make_buffer(p.out);
  for (int o = 0; o < p.out; ++o) {
    p.b[o] = l.bias[o];
    for (int i = 0; i < p.in; ++i) {
      p.w[static_cast<std::size_t>(i) * p.out + o] =
          l.weight[static_cast<std::size_t>(o) * p.in + to_torch_index(i)];
    }
  }
  return p;
}

// y[n] = relu?(W x[n] + b) for NI images; NV = out / 16 (fc1: 8, fc2: 4).
template <int NI, int NV>
NAVRL_AVX512 void linear_tile(const PackedLinear& l, const float* const* x, float* const* y,
                              bool relu) {
  __m512 acc[NI][NV];
#pragma GCC unroll 16
  for (int j = 0; j < NV; ++j) {
#pragma GCC unroll 16
    for (int n = 0; n < NI; ++n) acc[n][j] = _mm512_load_ps(l.b.get() + j * kLanes);
  }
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
#pragma GCC unroll 16
  for (int n = 0; n < NI; ++n) {
#pragma GCC unroll 16
    for (int j = 0; j < NV; ++j) {
      _mm512_storeu_ps(y[n] + j * kLanes, relu ? relu16(acc[n][j]) : acc[n][j]);
    }
  }
}

template <int NV>
void linear_nv(const PackedLinear& l, int images, const float* const* x, float* const* y,
               bool relu) {
  switch (images) {
    case 1:
      return linear_tile<1, NV>(l, x, y, relu);
    case 2:
      return linear_tile<2, NV>(l, x, y, relu);
    default:
      return linear_tile<kFcImages, NV>(l, x, y, relu);
  }
}

void linear(const PackedLinear& l, int images, const float* const* x, float* const* y, bool relu) {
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

struct Block {
  ChannelAffine bn1;
  PackedConv conv1, conv2, shortcut;
  Plane activated, hidden, out;  // relu(bn1(x)), relu(conv1(.)), shortcut(x) + conv2(hidden)
};

// Owns its scratch planes: one instance per thread.
class Avx512Encoder final : public EncoderInference {
 public:
  explicit Avx512Encoder(const FoldedEncoder& f) : height_(f.height), width_(f.width) {
    conv1_ = pack(f.conv1);
    conv2_ = pack(f.conv2);
    // Each plane's border is the padding of the convolution that reads it.
    image_ = Plane(height_, width_, 1, conv1_.pad);
    int h = out_size(height_, conv1_), w = out_size(width_, conv1_);
    c1_ = Plane(h, w, conv1_.out, conv2_.pad);
    h = out_size(h, conv2_);
    w = out_size(w, conv2_);
    c2_ = Plane(h, w, conv2_.out, 0);
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
      const FoldedResBlock& fb = f.blocks[i];
      Block& b = blocks_[i];
      b.bn1 = fb.bn1;
      b.conv1 = pack(fb.conv1);
      b.conv2 = pack(fb.conv2);
      b.shortcut = pack(fb.shortcut);
      b.activated = Plane(h, w, b.conv1.in, b.conv1.pad);
      h = out_size(h, b.conv1);
      w = out_size(w, b.conv1);
      b.hidden = Plane(h, w, b.conv1.out, b.conv2.pad);
      b.out = Plane(h, w, b.conv2.out, 0);
    }
    if (h != f.final_height || w != f.final_width || blocks_.back().out.c() != f.final_channels ||
        f.fc1.in_features != h * w * f.final_channels) {
      throw std::invalid_argument("avx512 encoder: fc1 does not match the last feature map");
    }
    // Our flatten order is (y, x, c); torch's is (c, y, x).
    const int c = f.final_channels, hw = h * w;
    fc1_ = pack(f.fc1, [c, hw](int i) { return (i % c) * hw + i / c; });
    fc2_ = pack(f.fc2_mu, [](int i) { return i; });
    if (fc2_.out != kLatentDim || fc2_.in != fc1_.out) {
      throw std::invalid_argument("avx512 encoder: fc2 is not fc1.out -> 64");
    }
    features_ = make_buffer(static_cast<std::size_t>(kFcImages) * fc1_.in);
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

  const char* name() const override { return "avx512_direct"; }
  int height() const override { return height_; }
  int width() const override { return width_; }

 private:
  static int out_size(int in, const PackedConv& c) { return (in + 2 * c.pad - c.k) / c.stride + 1; }

  // One image through conv1 ... relu(block3) into `features` (HWC flattened).
  void convolutions(const float* depth, float* features) {
    for (int y = 0; y < height_; ++y) {
      std::memcpy(image_.at(y, 0), depth + static_cast<std::size_t>(y) * width_,
                  width_ * sizeof(float));
    }
    conv(conv1_, image_, c1_, false, /*relu=*/true);
    conv(conv2_, c1_, c2_, false, false);
    const Plane* x = &c2_;
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
      Block& b = blocks_[i];
      const bool last = i + 1 == blocks_.size();  // the encoder's ReLU before flatten
      affine_relu(b.bn1, *x, b.activated);
      conv(b.conv1, b.activated, b.hidden, false, /*relu=*/true);
      conv(b.shortcut, *x, b.out, false, false);
      conv(b.conv2, b.hidden, b.out, /*accumulate=*/true, /*relu=*/last);
      x = &b.out;
    }
    std::memcpy(features, x->at(0, 0), static_cast<std::size_t>(fc1_.in) * sizeof(float));
  }

  int height_, width_;
  PackedConv conv1_, conv2_;
  std::array<Block, 3> blocks_;
  PackedLinear fc1_, fc2_;
  Plane image_, c1_, c2_;
  Buffer features_, hidden_;  // [kFcImages][fc1 in], [kFcImages][fc1 out]
  float* features_ptr_[kFcImages] = {};
  float* hidden_ptr_[kFcImages] = {};
};

}  // namespace

bool cpu_has_avx512() { return __builtin_cpu_supports("avx512f"); }

std::unique_ptr<EncoderInference> make_avx512_encoder(const FoldedEncoder& weights) {
  if (!cpu_has_avx512()) throw std::runtime_error("avx512 encoder: this CPU has no AVX-512F");
  return std::make_unique<Avx512Encoder>(weights);
}

}  // namespace navrl::nets
