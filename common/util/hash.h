#pragma once
// Integrity checks for what crosses process boundaries: CRC-32 for experience and depth
// payloads (cheap, catches corruption), SHA-256 for weights (catches tampering too).

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace navrl {

using Sha256 = std::array<std::uint8_t, 32>;

Sha256 sha256(const void* data, std::size_t size);

// Incremental SHA-256 over several pieces.
class Sha256Builder {
 public:
  Sha256Builder();
  ~Sha256Builder();
  Sha256Builder(const Sha256Builder&) = delete;
  Sha256Builder& operator=(const Sha256Builder&) = delete;
  Sha256Builder& update(const void* data, std::size_t size);
  Sha256 finish();

 private:
  void* ctx_;  // EVP_MD_CTX
};
std::string to_hex(const Sha256& digest);

// Incremental CRC-32 (zlib polynomial); start with crc = 0.
std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size);

}  // namespace navrl
