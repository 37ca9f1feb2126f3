// Statistics of repetitions (host/stats.h) against values computed by hand.
#include "host/stats.h"

#include <gtest/gtest.h>

#include <vector>

namespace trajbench::host {
namespace {

TEST(Stats, MedianOfOddAndEvenCounts) {
  EXPECT_EQ(Median({3, 1, 2}), 2);
  EXPECT_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_TRUE(std::isnan(Median({})));
}

// n = 10: P(Binomial(10, 1/2) < 2) = 11/1024, so [x_(2), x_(9)] covers the
// median with 1 - 22/1024; j = 3 would cover only 1 - 112/1024 < 95 %.
TEST(Stats, MedianIntervalFromOrderStatistics) {
  Interval i = MedianInterval({10, 1, 9, 2, 8, 3, 7, 4, 6, 5});
  EXPECT_EQ(i.low, 2);
  EXPECT_EQ(i.high, 9);
  EXPECT_DOUBLE_EQ(i.coverage, 1 - 22.0 / 1024);
  // Below 6 values no interval reaches 95 %: [min, max], 1 - 2^(1-n).
  Interval five = MedianInterval({5, 1, 4, 2, 3});
  EXPECT_EQ(five.low, 1);
  EXPECT_EQ(five.high, 5);
  EXPECT_DOUBLE_EQ(five.coverage, 1 - 1.0 / 16);
}

// Separated samples of 5: U = 0, and 2 of the C(10, 5) = 252 orderings are
// as extreme, p = 2/252 exactly.
TEST(Stats, MannWhitneyExactForSmallSamples) {
  EXPECT_NEAR(MannWhitneyP({1, 2, 3, 4, 5}, {6, 7, 8, 9, 10}), 2.0 / 252,
              1e-15);
  // Interleaved: the middle of the distribution, p = 1.
  EXPECT_NEAR(MannWhitneyP({1, 4, 5, 8, 9}, {2, 3, 6, 7, 10}), 1.0, 1e-12);
}

// With ties, the normal approximation with tie and continuity corrections:
// a = {1, 1, 2}, b = {2, 3, 3}: a's midranks 1.5, 1.5, 3.5 give U = 0.5,
// mean 4.5, variance 9/12 (7 - 18/30) = 4.8, z = (4 - 0.5) / sqrt(4.8).
TEST(Stats, MannWhitneyNormalApproximationWithTies) {
  EXPECT_NEAR(MannWhitneyP({1, 1, 2}, {2, 3, 3}),
              std::erfc(3.5 / std::sqrt(4.8) / std::sqrt(2.0)), 1e-12);
}

TEST(Stats, RatioOfMediansWithABootstrapInterval) {
  std::vector<double> a = {1.0, 1.1, 0.9, 1.05, 0.95};
  std::vector<double> b;
  for (double x : a) b.push_back(2 * x);
  Ratio r = MedianRatio(a, b);
  EXPECT_DOUBLE_EQ(r.value, 2.0);
  EXPECT_LE(r.interval.low, 2.0);
  EXPECT_GE(r.interval.high, 2.0);
  EXPECT_GT(r.interval.low, 1.5);  // The samples do not overlap.
  // Deterministic: the same data give the same interval.
  EXPECT_EQ(MedianRatio(a, b).interval.low, r.interval.low);
}

}  // namespace
}  // namespace trajbench::host
