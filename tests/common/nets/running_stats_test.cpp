// The running normaliser statistics follow rl_games' RunningMeanStd update (prior of one
// pseudo-sample N(0, 1), unbiased batch variances), derived by hand below.
#include "nets/running_stats.h"

#include <gtest/gtest.h>

namespace navrl::nets {
namespace {

TEST(RunningStats, PriorIsOneSampleOfMeanZeroVarianceOne) {
  const RunningStats s(2);
  EXPECT_EQ(s.count(), 1.0);
  EXPECT_EQ(s.mean(1), 0.0);
  EXPECT_EQ(s.var(0), 1.0);
}

TEST(RunningStats, UpdatesAsRlGamesRunningMeanStd) {
  RunningStats s(1);
  // Batch {1, 3}: mean 2, unbiased variance ((1-2)^2 + (3-2)^2) / 1 = 2. With the prior
  // (n 1, m 0, v 1): d = 2, n' = 3, m' = 0 + 2 * 2 / 3 = 4/3,
  // v' = (1 * 1 + 2 * 2 + 4 * 1 * 2 / 3) / 3 = (23/3) / 3 = 23/9.
  const float a[2] = {1.f, 3.f};
  s.add(a, 2, 1);
  EXPECT_DOUBLE_EQ(s.count(), 3.0);
  EXPECT_DOUBLE_EQ(s.mean(0), 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.var(0), 23.0 / 9.0);
  // Batch {5}: one row, variance 0. d = 11/3, n' = 4, m' = 4/3 + (11/3) / 4 = 2.25,
  // v' = (23/9 * 3 + 0 + (121/9) * 3 * 1 / 4) / 4 = (23/3 + 121/12) / 4 = 4.4375.
  const float b[1] = {5.f};
  s.add(b, 1, 1);
  EXPECT_DOUBLE_EQ(s.count(), 4.0);
  EXPECT_DOUBLE_EQ(s.mean(0), 2.25);
  EXPECT_DOUBLE_EQ(s.var(0), 4.4375);
}

TEST(RunningStats, StridedColumnsAndMoments) {
  // Rows of 3 floats; statistics of column 1 only (offset 1): {2, 4} -> mean 3, var 2.
  const float x[6] = {9.f, 2.f, 9.f, 9.f, 4.f, 9.f};
  RunningStats a(1), b(1);
  a.add(x, 2, 3, 1);
  const double m = 3.0, v = 2.0;
  b.add_moments(2, &m, &v);
  EXPECT_DOUBLE_EQ(a.mean(0), b.mean(0));
  EXPECT_DOUBLE_EQ(a.var(0), b.var(0));
  // d = 3, n' = 3, m' = 2, v' = (1 + 4 + 9 * 2 / 3) / 3 = 11/3.
  EXPECT_DOUBLE_EQ(a.mean(0), 2.0);
  EXPECT_DOUBLE_EQ(a.var(0), 11.0 / 3.0);
}

TEST(RunningStats, TextRoundTripIsExactAndEarlierFormatsConvert) {
  RunningStats s(2);
  const float x[4] = {0.1f, 0.7f, 1e-3f, 12345.f};
  s.add(x, 2, 2);
  const RunningStats r = RunningStats::deserialize(s.serialize());
  EXPECT_EQ(r.count(), s.count());
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(r.mean(i), s.mean(i));
    EXPECT_EQ(r.var(i), s.var(i));
  }
  // The format before the prior: "dims count mean... M2...": var = M2 / count.
  const RunningStats old = RunningStats::deserialize("1 0x1p+2 0x1p+1 0x1p+3 ");
  EXPECT_EQ(old.count(), 4.0);
  EXPECT_EQ(old.mean(0), 2.0);
  EXPECT_EQ(old.var(0), 2.0);
  EXPECT_THROW(RunningStats::deserialize("rms2 2 0x1p+0"), std::invalid_argument);
  EXPECT_THROW(RunningStats::deserialize(""), std::invalid_argument);
}

}  // namespace
}  // namespace navrl::nets
