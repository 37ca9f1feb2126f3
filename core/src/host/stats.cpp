#include "host/stats.h"

#include <algorithm>
#include <cstdint>
#include <random>

namespace trajbench::host {

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Interval MedianInterval(std::vector<double> v) {
  Interval out;
  const int n = static_cast<int>(v.size());
  if (n < 2) return out;
  std::sort(v.begin(), v.end());
  // cdf[j] = P(Binomial(n, 1/2) < j), by the recurrence of the pmf.
  std::vector<double> pmf(n + 1);
  pmf[0] = std::pow(0.5, n);
  for (int k = 1; k <= n; ++k) pmf[k] = pmf[k - 1] * (n - k + 1) / k;
  int best = 1;
  double below = 0;  // P(X < j).
  for (int j = 1; j <= n / 2; ++j) {
    below += pmf[j - 1];
    if (1 - 2 * below >= 0.95) best = j;
  }
  double below_best = 0;
  for (int k = 0; k < best; ++k) below_best += pmf[k];
  out.low = v[best - 1];
  out.high = v[n - best];
  out.coverage = 1 - 2 * below_best;
  return out;
}

Ratio MedianRatio(const std::vector<double>& a, const std::vector<double>& b) {
  Ratio r;
  if (a.empty() || b.empty()) return r;
  r.value = Median(b) / Median(a);
  std::mt19937_64 rng(20061201);
  std::vector<double> ratios, ra(a.size()), rb(b.size());
  constexpr int kResamples = 2000;
  ratios.reserve(kResamples);
  std::uniform_int_distribution<size_t> pick_a(0, a.size() - 1),
      pick_b(0, b.size() - 1);
  for (int s = 0; s < kResamples; ++s) {
    for (double& x : ra) x = a[pick_a(rng)];
    for (double& x : rb) x = b[pick_b(rng)];
    ratios.push_back(Median(rb) / Median(ra));
  }
  std::sort(ratios.begin(), ratios.end());
  r.interval.low = ratios[static_cast<size_t>(0.025 * (kResamples - 1))];
  r.interval.high = ratios[static_cast<size_t>(0.975 * (kResamples - 1))];
  r.interval.coverage = 0.95;
  return r;
}

double MannWhitneyP(const std::vector<double>& a,
                    const std::vector<double>& b) {
  const size_t n1 = a.size(), n2 = b.size();
  if (n1 == 0 || n2 == 0) return NAN;
  // Midranks of the pooled sample.
  std::vector<std::pair<double, int>> pooled;
  for (double x : a) pooled.push_back({x, 0});
  for (double x : b) pooled.push_back({x, 1});
  std::sort(pooled.begin(), pooled.end());
  const size_t n = pooled.size();
  double rank_a = 0, ties = 0;
  bool tied = false;
  for (size_t i = 0; i < n;) {
    size_t j = i;
    while (j < n && pooled[j].first == pooled[i].first) ++j;
    const double mid = 0.5 * (i + 1 + j);  // Ranks i+1 .. j.
    const double t = static_cast<double>(j - i);
    if (t > 1) {
      tied = true;
      ties += t * t * t - t;
    }
    for (size_t k = i; k < j; ++k) {
      if (pooled[k].second == 0) rank_a += mid;
    }
    i = j;
  }
  const double u = rank_a - n1 * (n1 + 1) / 2.0;
  const double mean = n1 * n2 / 2.0;
  if (!tied && n1 <= 20 && n2 <= 20) {
    // c[i][j][k]: orderings of i values of a and j of b with U = k (Mann
    // and Whitney 1947's recurrence on the largest value).
    const size_t max_u = n1 * n2;
    std::vector<std::vector<std::vector<double>>> c(
        n1 + 1, std::vector<std::vector<double>>(n2 + 1));
    for (size_t i = 0; i <= n1; ++i) {
      for (size_t j = 0; j <= n2; ++j) {
        c[i][j].assign(i * j + 1, 0);
        if (i == 0 || j == 0) {
          c[i][j][0] = 1;
          continue;
        }
        // The largest value is from a (adds j to U) or from b (adds 0).
        for (size_t k = 0; k <= (i - 1) * j; ++k)
          c[i][j][k + j] += c[i - 1][j][k];
        for (size_t k = 0; k <= i * (j - 1); ++k) c[i][j][k] += c[i][j - 1][k];
      }
    }
    const std::vector<double>& count = c[n1][n2];
    double total = 0;
    for (double x : count) total += x;
    const double d = std::abs(u - mean);
    double tail = 0;
    for (size_t k = 0; k <= max_u; ++k) {
      if (std::abs(static_cast<double>(k) - mean) >= d - 1e-9) tail += count[k];
    }
    return std::min(1.0, tail / total);
  }
  const double var =
      n1 * n2 / 12.0 * ((n + 1) - ties / (static_cast<double>(n) * (n - 1)));
  if (var <= 0) return 1.0;
  const double z = (std::abs(u - mean) - 0.5) / std::sqrt(var);
  return std::min(1.0, std::erfc(std::max(0.0, z) / std::sqrt(2.0)));
}

}  // namespace trajbench::host
