#include "nets/vae_inference.h"

#include <torch/torch.h>

#include <cstring>

#include "nets/net_blob.h"
#include "nets/vae.h"

namespace navrl::nets {

std::vector<std::uint8_t> vae_model_blob(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() >= 4 && bytes[0] == 'P' && bytes[1] == 'K') return bytes;  // zip archive
  if (bytes.size() < 16) {
    throw BlobError("VAE file of " + std::to_string(bytes.size()) +
                    " bytes is neither a model blob nor a checkpoint");
  }
  std::uint64_t size = 0;
  std::memcpy(&size, bytes.data() + 8, 8);
  if (size > bytes.size() - 16) throw BlobError("VAE checkpoint is truncated (model part)");
  return std::vector<std::uint8_t>(bytes.begin() + 16,
                                   bytes.begin() + 16 + static_cast<long>(size));
}

std::vector<std::uint8_t> encoder_blob_of(const std::vector<std::uint8_t>& vae_model, int height,
                                          int width) {
  Vae vae(height, width);
  load_module(*vae, vae->architecture(), vae_model);
  return save_module(*vae->encoder, vae->encoder->architecture());
}

struct VaeReconstruction::Impl {
  Impl(int h, int w) : vae(h, w), height(h), width(w) {}
  Vae vae;
  int height, width;
};

VaeReconstruction::VaeReconstruction(const std::vector<std::uint8_t>& vae_model, int height,
                                     int width)
    : impl_(std::make_unique<Impl>(height, width)) {
  load_module(*impl_->vae, impl_->vae->architecture(), vae_model);
  impl_->vae->eval();
}

VaeReconstruction::~VaeReconstruction() = default;

void VaeReconstruction::reconstruct(const float* depth, int n, float* out) {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(depth),
                                           {n, 1, impl_->height, impl_->width}, torch::kFloat32);
  const torch::Tensor r = impl_->vae->forward(x, false).reconstruction.contiguous();
  std::memcpy(out, r.data_ptr<float>(), static_cast<std::size_t>(r.numel()) * sizeof(float));
}

}  // namespace navrl::nets
