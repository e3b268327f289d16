#pragma once
// Actor-side inference of the VAE encoder: depth images in, mu out (the policy consumes mu,
// DESIGN.md §6). One interface, two implementations: libtorch's module forward (the
// reference) and a fast path built from the same weights. Torch-free header: the actor
// includes it without paying for <torch/torch.h>.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace navrl::nets {

class EncoderInference {
 public:
  virtual ~EncoderInference() = default;
  // depth: [batch][height][width] normalised floats (row-major); mu: [batch][64].
  virtual void mu(const float* depth, int batch, float* mu) = 0;
  virtual const char* name() const = 0;
  virtual int height() const = 0;
  virtual int width() const = 0;
};

// "vae_encoder/<H>x<W>/latent64" (defined with the network in nets/vae.cpp).
std::string encoder_architecture(int height, int width);

// `blob` is a VaeEncoder saved with save_module(encoder, encoder_architecture(h, w)); both
// throw BlobError for a blob of another architecture. Inference runs on the calling thread
// (one intra-op thread, as an actor pinned to one core).
std::unique_ptr<EncoderInference> make_torch_encoder(const std::vector<std::uint8_t>& blob,
                                                     int height, int width);
// The fast path's arithmetic. kBf16 rounds the convolutions' inputs and weights to bf16 and
// sums in fp32 (AVX512-BF16 CPUs only); kFp32 reproduces libtorch to fp32 rounding.
enum class EncoderPrecision { kFp32, kBf16 };

// A precision setting `key` ("actor.encoder_precision", "vae.precision"): "fp32", "bf16", or
// "auto" (bf16 where this CPU has AVX512-BF16). Throws std::invalid_argument naming `key` for
// another name, and for "bf16" on a CPU without it.
EncoderPrecision precision_setting(const std::string& key, const std::string& name);
// precision_setting("actor.encoder_precision", name).
EncoderPrecision encoder_precision(const std::string& name);
const char* to_string(EncoderPrecision p);

std::unique_ptr<EncoderInference> make_fast_encoder(
    const std::vector<std::uint8_t>& blob, int height, int width,
    EncoderPrecision precision = EncoderPrecision::kFp32);

}  // namespace navrl::nets
