#pragma once
// Running mean and variance of a vector quantity (per dimension), updated exactly as
// rl_games' RunningMeanStd (the normaliser the thesis trained with, §6.3.2) updates its
// buffers: the prior is one pseudo-sample of mean 0 and variance 1 (count starts at 1),
// and each batch of n rows contributes its mean m_b and its unbiased variance v_b:
//   d = m_b - m,  n' = n + n_b,  m' = m + d n_b / n',
//   v' = (v n + v_b n_b + d^2 n n_b / n') / n'.
// Used for the PPO state and value normalisers (DESIGN.md §7); torch-free so tests and the
// actor can use it without libtorch.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace navrl::nets {

class RunningStats {
 public:
  explicit RunningStats(std::size_t dims = 1) : mean_(dims, 0.0), var_(dims, 1.0) {}

  // Adds n rows of x, each `stride` floats apart, using dims() values from `offset`. One
  // row has no unbiased variance: it counts with variance 0 (torch would give NaN).
  void add(const float* x, std::size_t n, std::size_t stride, std::size_t offset = 0);
  // Adds a batch given by its size, per-dimension means and unbiased variances.
  void add_moments(double n, const double* mean, const double* var);

  std::size_t dims() const { return mean_.size(); }
  double count() const { return count_; }  // rows added + the prior's 1
  double mean(std::size_t i) const { return mean_[i]; }
  double var(std::size_t i) const { return var_[i]; }

  // Bit-exact text round trip (hex floats), for checkpoints. deserialize also reads the
  // format of earlier versions (count, mean, M2 without a prior) and converts it.
  std::string serialize() const;
  static RunningStats deserialize(const std::string& text);

 private:
  double count_ = 1;
  std::vector<double> mean_, var_;
};

}  // namespace navrl::nets
