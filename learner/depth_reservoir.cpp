#include "learner/depth_reservoir.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace navrl::learner {

DepthReservoir::DepthReservoir(std::size_t capacity, std::size_t pixels)
    : capacity_(capacity), pixels_(pixels) {}

void DepthReservoir::add(const std::uint16_t* depth_mm, std::uint16_t range_mm,
                         std::mt19937_64& rng) {
  std::size_t slot = count_;
  if (count_ >= capacity_) slot = std::uniform_int_distribution<std::uint64_t>(0, seen_)(rng);
  ++seen_;
  if (slot >= capacity_) return;
  if (slot >= count_) {
    frames_.resize((count_ + 1) * pixels_);
    ++count_;
  }
  std::copy(depth_mm, depth_mm + pixels_, frames_.begin() + static_cast<long>(slot * pixels_));
  range_mm_ = range_mm;
}

void DepthReservoir::sample(std::size_t n, std::mt19937_64& rng, float* dst) const {
  if (count_ == 0) throw std::logic_error("depth reservoir: sample() while empty");
  const float scale = 1.0f / static_cast<float>(range_mm_);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = std::uniform_int_distribution<std::size_t>(0, count_ - 1)(rng);
    const std::uint16_t* src = frame(k);
    float* out = dst + i * pixels_;
    for (std::size_t p = 0; p < pixels_; ++p) out[p] = std::min(1.0f, src[p] * scale);
  }
}

std::vector<std::uint8_t> DepthReservoir::frame_bytes() const {
  const auto* b = reinterpret_cast<const std::uint8_t*>(frames_.data());
  return std::vector<std::uint8_t>(b, b + frames_.size() * sizeof(std::uint16_t));
}

void DepthReservoir::restore(std::size_t count, std::uint64_t seen, std::uint16_t range_mm,
                             const std::vector<std::uint8_t>& bytes, const std::string& what) {
  if (seen < count || range_mm == 0) {
    throw std::runtime_error(what + ": reservoir of " + std::to_string(count) + " frames with " +
                             std::to_string(seen) + " seen and a range of " +
                             std::to_string(range_mm) + " mm is impossible");
  }
  if (bytes.size() != count * pixels_ * sizeof(std::uint16_t)) {
    throw std::runtime_error(what + ": reservoir holds " + std::to_string(bytes.size()) +
                             " bytes, expected " + std::to_string(count) + " frames of " +
                             std::to_string(pixels_) + " pixels");
  }
  frames_.resize(count * pixels_);
  if (!bytes.empty()) std::memcpy(frames_.data(), bytes.data(), bytes.size());
  count_ = count;
  seen_ = seen;
  range_mm_ = range_mm;
}

}  // namespace navrl::learner
