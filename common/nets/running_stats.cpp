#include "nets/running_stats.h"

#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace navrl::nets {

void RunningStats::add(const float* x, std::size_t n, std::size_t stride, std::size_t offset) {
  if (n == 0) return;
  RunningStats batch(dims());
  batch.count_ = static_cast<double>(n);
  for (std::size_t i = 0; i < dims(); ++i) {
    double sum = 0;
    for (std::size_t r = 0; r < n; ++r) sum += x[r * stride + offset + i];
    const double m = sum / static_cast<double>(n);
    double m2 = 0;
    for (std::size_t r = 0; r < n; ++r) {
      const double d = x[r * stride + offset + i] - m;
      m2 += d * d;
    }
    batch.mean_[i] = m;
    batch.m2_[i] = m2;
  }
  merge(batch);
}

void RunningStats::merge(const RunningStats& o) {
  if (o.dims() != dims()) {
    throw std::invalid_argument("RunningStats::merge: " + std::to_string(o.dims()) +
                                " dimensions, expected " + std::to_string(dims()));
  }
  if (o.count_ == 0) return;
  const double n = count_ + o.count_;
  for (std::size_t i = 0; i < dims(); ++i) {
    const double delta = o.mean_[i] - mean_[i];
    mean_[i] += delta * o.count_ / n;
    m2_[i] += o.m2_[i] + delta * delta * count_ * o.count_ / n;
  }
  count_ = n;
}

std::string RunningStats::serialize() const {
  std::ostringstream os;
  char buf[64];
  auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, "%a ", v);
    os << buf;
  };
  os << dims() << ' ';
  put(count_);
  for (double v : mean_) put(v);
  for (double v : m2_) put(v);
  return os.str();
}

RunningStats RunningStats::deserialize(const std::string& text) {
  std::istringstream is(text);
  std::size_t dims = 0;
  if (!(is >> dims) || dims == 0 || dims > 1 << 20)
    throw std::invalid_argument("running statistics: bad dimension record");
  RunningStats s(dims);
  std::string tok;
  auto get = [&]() {
    if (!(is >> tok)) throw std::invalid_argument("running statistics: truncated record");
    return std::strtod(tok.c_str(), nullptr);
  };
  s.count_ = get();
  for (double& v : s.mean_) v = get();
  for (double& v : s.m2_) v = get();
  return s;
}

}  // namespace navrl::nets
