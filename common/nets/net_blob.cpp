#include "nets/net_blob.h"

#include <torch/torch.h>

#include <sstream>

namespace navrl::nets {
namespace {

constexpr const char* kArchitectureKey = "navrl_architecture";

std::vector<std::uint8_t> to_bytes(torch::serialize::OutputArchive& archive) {
  std::ostringstream os(std::ios::binary);
  archive.save_to(os);
  const std::string s = os.str();
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

void from_bytes(torch::serialize::InputArchive& archive, const std::vector<std::uint8_t>& blob) {
  try {
    archive.load_from(reinterpret_cast<const char*>(blob.data()), blob.size());
  } catch (const c10::Error& e) {
    throw BlobError("network blob of " + std::to_string(blob.size()) +
                    " bytes is not a libtorch archive (truncated or corrupt)");
  }
}

std::string read_architecture(torch::serialize::InputArchive& archive) {
  c10::IValue value;
  if (!archive.try_read(kArchitectureKey, value) || !value.isString()) {
    throw BlobError("network blob has no navrl architecture record (not a navrl network)");
  }
  return value.toStringRef();
}

}  // namespace

std::vector<std::uint8_t> save_module(torch::nn::Module& module, const std::string& architecture) {
  torch::serialize::OutputArchive archive;
  archive.write(kArchitectureKey, c10::IValue(architecture));
  module.save(archive);
  return to_bytes(archive);
}

void load_module(torch::nn::Module& module, const std::string& architecture,
                 const std::vector<std::uint8_t>& blob) {
  torch::serialize::InputArchive archive;
  from_bytes(archive, blob);
  const std::string got = read_architecture(archive);
  if (got != architecture) {
    throw BlobError("network blob is for architecture '" + got + "', expected '" + architecture +
                    "'");
  }
  try {
    torch::NoGradGuard no_grad;
    module.load(archive);
  } catch (const c10::Error& e) {
    throw BlobError("network blob for '" + architecture +
                    "' does not match the network's parameters: " + e.what_without_backtrace());
  }
}

std::string blob_architecture(const std::vector<std::uint8_t>& blob) {
  torch::serialize::InputArchive archive;
  from_bytes(archive, blob);
  return read_architecture(archive);
}

std::vector<std::uint8_t> save_optimizer(torch::optim::Optimizer& optimizer) {
  torch::serialize::OutputArchive archive;
  optimizer.save(archive);
  return to_bytes(archive);
}

void load_optimizer(torch::optim::Optimizer& optimizer, const std::vector<std::uint8_t>& blob) {
  torch::serialize::InputArchive archive;
  from_bytes(archive, blob);
  try {
    optimizer.load(archive);
  } catch (const c10::Error& e) {
    throw BlobError(std::string("optimizer blob does not match the optimizer: ") +
                    e.what_without_backtrace());
  }
}

}  // namespace navrl::nets
