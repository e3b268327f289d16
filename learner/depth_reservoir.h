#pragma once
// The learner's depth reservoir (DESIGN.md §6): a uniform sample of every depth frame the
// actors sent (reservoir sampling, Algorithm R), from which each VAE fine-tuning round
// draws its batches. Frames stay in millimetres (uint16) as they travel. DDS- and
// torch-free; the random draws come from the learner's RNG, passed in, so a sync run is
// reproducible from its checkpoint.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace navrl::learner {

class DepthReservoir {
 public:
  // capacity: frames kept; pixels: H x W of every frame.
  DepthReservoir(std::size_t capacity, std::size_t pixels);

  // Frame n (0-based count of frames offered so far) is kept while the reservoir has room;
  // afterwards it replaces kept frame j ~ U{0..n} if j < capacity (one draw from `rng`).
  // depth_mm: `pixels` values; range_mm: the depth that normalises to 1 (max range).
  void add(const std::uint16_t* depth_mm, std::uint16_t range_mm, std::mt19937_64& rng);

  // n frames drawn uniformly with replacement (one draw each), normalised to [0, 1], into
  // dst[n][pixels]. The reservoir must not be empty.
  void sample(std::size_t n, std::mt19937_64& rng, float* dst) const;

  std::size_t size() const { return count_; }
  std::size_t pixels() const { return pixels_; }
  std::uint64_t seen() const { return seen_; }
  std::uint16_t range_mm() const { return range_mm_; }
  const std::uint16_t* frame(std::size_t k) const { return frames_.data() + k * pixels_; }

  // Checkpoint state: the kept frames as bytes, plus size(), seen() and range_mm().
  std::vector<std::uint8_t> frame_bytes() const;
  // Throws std::runtime_error naming `what` if the bytes are not `count` frames or the
  // counts are impossible.
  void restore(std::size_t count, std::uint64_t seen, std::uint16_t range_mm,
               const std::vector<std::uint8_t>& bytes, const std::string& what);

 private:
  std::size_t capacity_, pixels_;
  std::vector<std::uint16_t> frames_;  // [count][pixels]
  std::size_t count_ = 0;
  std::uint64_t seen_ = 0;
  std::uint16_t range_mm_ = 10000;
};

}  // namespace navrl::learner
