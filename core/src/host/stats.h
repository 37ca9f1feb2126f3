// Statistics of repeated measurements, for the report's repetitions and for
// `trajbench compare`: medians, a distribution-free interval for the
// median, a bootstrap interval for a ratio of medians, and the Mann-Whitney
// U test.
#ifndef TRAJBENCH_HOST_STATS_H_
#define TRAJBENCH_HOST_STATS_H_

#include <cmath>
#include <vector>

namespace trajbench::host {

// The median; NaN for no values.
double Median(std::vector<double> v);

struct Interval {
  double low = NAN, high = NAN;
  double coverage = NAN;  // The interval's actual confidence level.
};

// The order-statistics interval for the median (Hahn and Meeker 1991,
// section 5.2): [x_(j), x_(n+1-j)] with the largest j whose coverage
// 1 - 2 P(Binomial(n, 1/2) < j) is at least 95 %. Below n = 6 no such j
// exists and the interval is [min, max], of coverage 1 - 2^(1-n) (93.8 %
// at n = 5). NaN for fewer than 2 values.
Interval MedianInterval(std::vector<double> v);

// median(b) / median(a) and its 95 % percentile-bootstrap interval (2000
// resamples of each side, a fixed seed: the same data give the same
// interval).
struct Ratio {
  double value = NAN;
  Interval interval;
};
Ratio MedianRatio(const std::vector<double>& a, const std::vector<double>& b);

// Two-sided p-value of the Mann-Whitney U test that a and b come from the
// same distribution: exact (the distribution of U by counting) without
// ties up to 20 values a side, otherwise the normal approximation with tie
// and continuity corrections. NaN if a side is empty.
double MannWhitneyP(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_STATS_H_
