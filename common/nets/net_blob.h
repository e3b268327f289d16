#pragma once
// Networks (and optimisers) to and from byte blobs, the payload the weights codec
// (messages/weights_codec.h) carries and checkpoints store. A blob is a libtorch archive
// with the architecture string inside: loading it into a network of another architecture
// is refused with a clear error, and a round trip is bit-exact (parameters and buffers,
// e.g. BatchNorm running statistics). Torch-free interface: safe to include anywhere.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace torch::nn {
class Module;
}
namespace torch::optim {
class Optimizer;
}

namespace navrl::nets {

class BlobError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::vector<std::uint8_t> save_module(torch::nn::Module& module, const std::string& architecture);
// Throws BlobError if the blob is not a navrl network archive or is for another
// architecture than `architecture`.
void load_module(torch::nn::Module& module, const std::string& architecture,
                 const std::vector<std::uint8_t>& blob);
// The architecture recorded in a blob (throws BlobError if it is not a navrl archive).
std::string blob_architecture(const std::vector<std::uint8_t>& blob);

std::vector<std::uint8_t> save_optimizer(torch::optim::Optimizer& optimizer);
void load_optimizer(torch::optim::Optimizer& optimizer, const std::vector<std::uint8_t>& blob);

}  // namespace navrl::nets
