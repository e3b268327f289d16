#pragma once
// The VAE from files, torch-free: the parameters blob inside a vae-train checkpoint or a
// vae_model.blob, the encoder blob actors need, and reconstructions for pictures.

#include <cstdint>
#include <memory>
#include <vector>

namespace navrl::nets {

// The VAE parameters blob from a VaeTrainer checkpoint ([u64 steps][u64 size][model][adam])
// or a parameters blob as is; throws BlobError for anything else.
std::vector<std::uint8_t> vae_model_blob(const std::vector<std::uint8_t>& bytes);
// The encoder part of a VAE parameters blob, as an ENCODER weights blob.
std::vector<std::uint8_t> encoder_blob_of(const std::vector<std::uint8_t>& vae_model, int height,
                                          int width);

class VaeReconstruction {
 public:
  VaeReconstruction(const std::vector<std::uint8_t>& vae_model, int height, int width);
  ~VaeReconstruction();
  // depth [n][H][W] normalised -> reconstruction from mu [n][H][W].
  void reconstruct(const float* depth, int n, float* out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace navrl::nets
