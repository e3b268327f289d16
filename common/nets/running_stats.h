#pragma once
// Running mean and variance of a vector quantity (per dimension), merged with the parallel
// algorithm of Chan et al. (count, mean, M2), so statistics from batches combine exactly as
// one pass over their union would. Used for the PPO state and value normalisers
// (DESIGN.md §7); torch-free so tests and the actor can use it without libtorch.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace navrl::nets {

class RunningStats {
 public:
  explicit RunningStats(std::size_t dims = 1) : mean_(dims, 0.0), m2_(dims, 0.0) {}

  // Adds n rows of x, each `stride` floats apart, using dims() values from `offset`.
  void add(const float* x, std::size_t n, std::size_t stride, std::size_t offset = 0);
  // Merges another set of statistics of the same dimension (throws std::invalid_argument).
  void merge(const RunningStats& other);

  std::size_t dims() const { return mean_.size(); }
  double count() const { return count_; }
  double mean(std::size_t i) const { return mean_[i]; }
  // Population variance; 1 before any data (an identity normaliser).
  double var(std::size_t i) const { return count_ > 0 ? m2_[i] / count_ : 1.0; }

  // Bit-exact text round trip (hex floats), for checkpoints.
  std::string serialize() const;
  static RunningStats deserialize(const std::string& text);

 private:
  double count_ = 0;
  std::vector<double> mean_, m2_;
};

}  // namespace navrl::nets
