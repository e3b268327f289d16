#include "nets/running_stats.h"

#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace navrl::nets {

namespace {
constexpr const char* kTag = "rms2";  // this format; earlier ones start with the dimension
}

void RunningStats::add(const float* x, std::size_t n, std::size_t stride, std::size_t offset) {
  if (n == 0) return;
  std::vector<double> m(dims()), v(dims());
  for (std::size_t i = 0; i < dims(); ++i) {
    double sum = 0;
    for (std::size_t r = 0; r < n; ++r) sum += x[r * stride + offset + i];
    m[i] = sum / static_cast<double>(n);
    double ss = 0;
    for (std::size_t r = 0; r < n; ++r) {
      const double d = x[r * stride + offset + i] - m[i];
      ss += d * d;
    }
    v[i] = n > 1 ? ss / static_cast<double>(n - 1) : 0.0;
  }
  add_moments(static_cast<double>(n), m.data(), v.data());
}

void RunningStats::add_moments(double n, const double* mean, const double* var) {
  if (n <= 0) return;
  const double total = count_ + n;
  for (std::size_t i = 0; i < dims(); ++i) {
    const double delta = mean[i] - mean_[i];
    const double m2 = var_[i] * count_ + var[i] * n + delta * delta * count_ * n / total;
    mean_[i] += delta * n / total;
    var_[i] = m2 / total;
  }
  count_ = total;
}

std::string RunningStats::serialize() const {
  std::ostringstream os;
  char buf[64];
  auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, "%a ", v);
    os << buf;
  };
  os << kTag << ' ' << dims() << ' ';
  put(count_);
  for (double v : mean_) put(v);
  for (double v : var_) put(v);
  return os.str();
}

RunningStats RunningStats::deserialize(const std::string& text) {
  std::istringstream is(text);
  std::string first;
  if (!(is >> first)) throw std::invalid_argument("running statistics: empty record");
  const bool current = first == kTag;
  std::size_t dims = 0;
  if (current) {
    if (!(is >> dims)) throw std::invalid_argument("running statistics: bad dimension record");
  } else {
    dims = static_cast<std::size_t>(std::strtoull(first.c_str(), nullptr, 10));
  }
  if (dims == 0 || dims > 1 << 20)
    throw std::invalid_argument("running statistics: bad dimension record");
  RunningStats s(dims);
  std::string tok;
  auto get = [&]() {
    if (!(is >> tok)) throw std::invalid_argument("running statistics: truncated record");
    return std::strtod(tok.c_str(), nullptr);
  };
  s.count_ = get();
  for (double& v : s.mean_) v = get();
  for (double& v : s.var_) v = get();
  if (!current) {
    // Earlier versions kept M2 and no prior: var = M2 / count (1 before any data).
    for (double& v : s.var_) v = s.count_ > 0 ? v / s.count_ : 1.0;
  }
  return s;
}

}  // namespace navrl::nets
