#include "nets/running_stats.h"

#include <gtest/gtest.h>

#include <random>

namespace navrl::nets {
namespace {

TEST(RunningStats, MergedBatchesEqualOnePassOverTheUnion) {
  std::mt19937_64 rng(4);
  std::normal_distribution<float> g(3.f, 2.f);
  std::vector<float> x(1000 * 5);
  for (float& v : x) v = g(rng);
  // Rows of 5 floats; statistics of dims 1..3 (offset 1).
  RunningStats parts(3), one(3);
  parts.add(x.data(), 100, 5, 1);
  parts.add(x.data() + 100 * 5, 1, 5, 1);
  RunningStats other(3);
  other.add(x.data() + 101 * 5, 899, 5, 1);
  parts.merge(other);
  one.add(x.data(), 1000, 5, 1);
  for (std::size_t i = 0; i < 3; ++i) {
    double mean = 0, var = 0;
    for (int r = 0; r < 1000; ++r) mean += x[r * 5 + 1 + i];
    mean /= 1000;
    for (int r = 0; r < 1000; ++r) var += (x[r * 5 + 1 + i] - mean) * (x[r * 5 + 1 + i] - mean);
    var /= 1000;
    EXPECT_NEAR(parts.mean(i), mean, 1e-9);
    EXPECT_NEAR(parts.var(i), var, 1e-9);
    EXPECT_NEAR(one.mean(i), mean, 1e-9);
    EXPECT_NEAR(one.var(i), var, 1e-9);
  }
  EXPECT_EQ(parts.count(), 1000);
}

TEST(RunningStats, AveragingVariancesWouldBeWrong) {
  // Two batches with different means: the union's variance includes the spread of the means.
  const float a[2] = {0.f, 0.f}, b[2] = {10.f, 10.f};
  RunningStats s(1), t(1);
  s.add(a, 2, 1);
  t.add(b, 2, 1);
  s.merge(t);
  EXPECT_DOUBLE_EQ(s.mean(0), 5.0);
  EXPECT_DOUBLE_EQ(s.var(0), 25.0);  // averaged per-batch variances would give 0
}

TEST(RunningStats, EmptyIsIdentityAndTextRoundTripIsExact) {
  RunningStats s(2);
  EXPECT_EQ(s.var(0), 1.0);
  EXPECT_EQ(s.mean(1), 0.0);
  const float x[4] = {0.1f, 0.7f, 1e-3f, 12345.f};
  s.add(x, 2, 2);
  const RunningStats r = RunningStats::deserialize(s.serialize());
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(r.mean(i), s.mean(i));
    EXPECT_EQ(r.var(i), s.var(i));
  }
  EXPECT_THROW(RunningStats::deserialize("2 0x1p+0"), std::invalid_argument);
  EXPECT_THROW(s.merge(RunningStats(3)), std::invalid_argument);
}

}  // namespace
}  // namespace navrl::nets
