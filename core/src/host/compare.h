// `trajbench compare A B`: two sets of results side by side, cell by cell
// (the model is Google Benchmark's tools/compare.py). A side is a results
// database (read-only) or a baseline file written by `scripts/baseline
// write`. Cells are matched by name (problem label and parameters, N and
// knots, method, seed), not by run key, so that two builds of a plugin are
// compared; repetitions of a cell are aggregated.
//
// Regressions (what `--fail-on regression` fails on), for a cell of A:
//   - it is not in B;
//   - its verdict was success and is not (local_optimum, uncertified,
//     infeasible, failed: verdict.h);
//   - it was feasible and is not (a new `solved (!)`);
//   - its status was solved and is acceptable, or solved or acceptable and
//     is neither;
//   - A solved it and its median objective moved by more than A's
//     objective_tolerance * max(1, |objective|).
// Improvements are the reverse of the first four; they are listed, never
// failed on. Timings are compared (ratio of medians with a 95 % bootstrap
// interval; the Mann-Whitney U test when both sides have 5 or more
// repetitions, significant below p = 0.05) and never a regression: this
// is what shared machines allow. A cell whose plugins or host were rebuilt
// between A and B (the `build` column) lists them: "rebuilt NAME: version#id
// -> version#id".
#ifndef TRAJBENCH_HOST_COMPARE_H_
#define TRAJBENCH_HOST_COMPARE_H_

#include <string>

namespace trajbench::host {

struct CompareResult {
  std::string text;  // In the requested format.
  int regressions = 0;
};

// format: md, csv or json. Throws UsageError for a side that is neither a
// trajbench database nor a baseline file (naming it) or an unknown format.
CompareResult Compare(const std::string& a, const std::string& b,
                      const std::string& format);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_COMPARE_H_
