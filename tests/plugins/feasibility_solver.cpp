// A solver that is not one: Gauss-Newton on the constraint violation alone,
// the objective ignored, and the feasible point it reaches returned as
// `solved` without multipliers. The harness must not count it a success
// where that point is not a minimizer: its KKT certificate (least-squares
// multipliers, kkt.h) fails on stationarity.
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <vector>

#include "trajbench/plugin.h"

namespace {

class FeasibilitySolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    trajbench::PluginMeta m;
    m.name = "feasibility-solver";
    m.version = "0.0";
    m.description =
        "Gauss-Newton on the constraint violation, objective ignored; "
        "claims solved (certificate tests)";
    return m;
  }
  explicit FeasibilitySolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp& nlp, const trajbench::SolveSettings& settings,
               trajbench::SolveResult* result) override {
    const trajbench::NlpDims d = nlp.dims();
    const int n = d.n, m = d.m;
    std::vector<double> zl(n), zu(n), gl(m), gu(m), g(m), jac(d.nnz_jac);
    std::vector<int> rows(d.nnz_jac), cols(d.nnz_jac);
    nlp.Bounds(zl.data(), zu.data(), gl.data(), gu.data());
    nlp.JacobianStructure(rows.data(), cols.data());
    std::vector<double> z(n);
    nlp.InitialPoint(z.data());
    for (int j = 0; j < n; ++j) z[j] = std::clamp(z[j], zl[j], zu[j]);
    using Sparse = Eigen::SparseMatrix<double>;
    for (int it = 0; it < 100; ++it) {
      if (nlp.EvalG(z.data(), g.data()) != trajbench::EvalStatus::kOk ||
          nlp.EvalJacobian(z.data(), jac.data()) !=
              trajbench::EvalStatus::kOk) {
        result->status = trajbench::SolveStatus::kEvalError;
        return;
      }
      // The violated sides: r_i = g_i - (violated bound).
      Eigen::VectorXd r = Eigen::VectorXd::Zero(m);
      double violation = 0;
      for (int i = 0; i < m; ++i) {
        if (g[i] > gu[i]) r[i] = g[i] - gu[i];
        if (g[i] < gl[i]) r[i] = g[i] - gl[i];
        violation = std::max(violation, std::abs(r[i]));
      }
      result->iterations = it;
      if (violation <= settings.feasibility_tolerance) break;
      // Minimum-norm Gauss-Newton step on the equality rows and the
      // violated inequality rows, over the variables that are not fixed:
      // dz = -J^T (J J^T + delta I)^{-1} r.
      std::vector<Eigen::Triplet<double>> entries;
      for (int e = 0; e < d.nnz_jac; ++e) {
        const int i = rows[e], k = cols[e];
        if ((gl[i] == gu[i] || r[i] != 0) && zl[k] != zu[k]) {
          entries.emplace_back(i, k, jac[e]);
        }
      }
      Sparse j(m, n);
      j.setFromTriplets(entries.begin(), entries.end());
      Sparse normal = j * j.transpose();
      Sparse reg(m, m);
      reg.setIdentity();
      normal += 1e-10 * reg;
      Eigen::SimplicialLDLT<Sparse> ldlt(normal);
      const Eigen::VectorXd dz = -(j.transpose() * ldlt.solve(r));
      for (int k = 0; k < n; ++k) z[k] = std::clamp(z[k] + dz[k], zl[k], zu[k]);
    }
    result->z = z;
    result->status = trajbench::SolveStatus::kSolved;
    result->native_message = "feasible (objective ignored)";
  }
};

}  // namespace

TRAJBENCH_PLUGIN(FeasibilitySolver);
