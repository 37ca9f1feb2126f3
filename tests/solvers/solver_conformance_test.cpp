// Solver conformance: every solver plugin of the build (and, for nlopt and
// newton, each algorithm variant below) over a fixed set of small NLPs
// with known solutions, through the same checks: the status, the point and
// the objective within stated tolerances, and that nothing throws across
// the boundary. A cell the plugin declares unsupported (kSkipped) is
// skipped with the plugin's reason. A solver added to the build is picked
// up by the loop over the registry.
//
// Settings of every cell: SolveSettings defaults (optimality 1e-8,
// feasibility 1e-9) with max_iterations = 100000 (steepest descent needs
// thousands of steps on Rosenbrock's valley) and a 5 s wall-time limit so
// that a cell cannot exceed the test budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "host/run.h"
#include "test_util.h"

namespace trajbench {
namespace {

using testing::BuildRegistry;

// A small dense NLP: every Jacobian entry and every lower-triangle Hessian
// entry is in the structure.
class SmallNlp : public Nlp {
 public:
  SmallNlp(int n, int m) : n_(n), m_(m) {}

  NlpDims dims() const noexcept override {
    return {n_, m_, n_ * m_, n_ * (n_ + 1) / 2};
  }
  void Bounds(double* z_l, double* z_u, double* g_l,
              double* g_u) const noexcept override {
    for (int j = 0; j < n_; ++j) {
      z_l[j] = zl_.empty() ? -kInfinity : zl_[j];
      z_u[j] = zu_.empty() ? kInfinity : zu_[j];
    }
    for (int i = 0; i < m_; ++i) {
      g_l[i] = gl_[i];
      g_u[i] = gu_[i];
    }
  }
  void InitialPoint(double* z) const noexcept override {
    for (int j = 0; j < n_; ++j) z[j] = x0_[j];
  }
  void JacobianStructure(int* rows, int* cols) const noexcept override {
    for (int i = 0, k = 0; i < m_; ++i) {
      for (int j = 0; j < n_; ++j, ++k) {
        rows[k] = i;
        cols[k] = j;
      }
    }
  }
  bool has_hessian() const noexcept override { return true; }
  void HessianStructure(int* rows, int* cols) const noexcept override {
    for (int r = 0, k = 0; r < n_; ++r) {
      for (int c = 0; c <= r; ++c, ++k) {
        rows[k] = r;
        cols[k] = c;
      }
    }
  }
  EvalStatus EvalF(const double* z, double* f) noexcept override {
    if (EvalStatus s = Domain(z); s != EvalStatus::kOk) return s;
    *f = F(z);
    return EvalStatus::kOk;
  }
  EvalStatus EvalGradF(const double* z, double* grad) noexcept override {
    if (EvalStatus s = Domain(z); s != EvalStatus::kOk) return s;
    GradF(z, grad);
    return EvalStatus::kOk;
  }
  EvalStatus EvalG(const double* z, double* g) noexcept override {
    if (EvalStatus s = Domain(z); s != EvalStatus::kOk) return s;
    G(z, g);
    return EvalStatus::kOk;
  }
  EvalStatus EvalJacobian(const double* z, double* values) noexcept override {
    if (EvalStatus s = Domain(z); s != EvalStatus::kOk) return s;
    Jac(z, values);
    return EvalStatus::kOk;
  }
  EvalStatus EvalHessian(const double* z, double obj_factor,
                         const double* lambda,
                         double* values) noexcept override {
    if (EvalStatus s = Domain(z); s != EvalStatus::kOk) return s;
    // Dense symmetric n x n, then its lower triangle.
    std::vector<double> h(n_ * n_, 0.0);
    Hess(z, obj_factor, lambda, h.data());
    for (int r = 0, k = 0; r < n_; ++r) {
      for (int c = 0; c <= r; ++c, ++k) values[k] = h[r * n_ + c];
    }
    return EvalStatus::kOk;
  }
  const char* last_error() const noexcept override { return error_.c_str(); }

  // Largest violation of bounds and constraints at z.
  double Violation(const std::vector<double>& z) {
    std::vector<double> zl(n_), zu(n_), gl(m_), gu(m_), g(m_);
    Bounds(zl.data(), zu.data(), gl.data(), gu.data());
    double v = 0.0;
    for (int j = 0; j < n_; ++j) v = std::max({v, zl[j] - z[j], z[j] - zu[j]});
    if (m_ > 0 && EvalG(z.data(), g.data()) != EvalStatus::kOk) return NAN;
    for (int i = 0; i < m_; ++i) v = std::max({v, gl[i] - g[i], g[i] - gu[i]});
    return v;
  }

  // The known solution.
  std::vector<double> x_star;
  double f_star = 0.0;

 protected:
  virtual double F(const double* z) = 0;
  virtual void GradF(const double* z, double* grad) = 0;
  virtual void G(const double*, double*) {}
  virtual void Jac(const double*, double*) {}  // Row-major m x n.
  // Adds obj_factor hess f + sum lambda_i hess g_i to h (dense n x n).
  virtual void Hess(const double* z, double obj_factor, const double* lambda,
                    double* h) = 0;
  virtual EvalStatus Domain(const double*) { return EvalStatus::kOk; }

  int n_, m_;
  std::vector<double> zl_, zu_, gl_, gu_, x0_;
  std::string error_;
};

// Rosenbrock (1960), unconstrained: x* = (1, 1), f* = 0, from (-1.2, 1).
class Rosenbrock final : public SmallNlp {
 public:
  Rosenbrock() : SmallNlp(2, 0) {
    x0_ = {-1.2, 1.0};
    x_star = {1.0, 1.0};
    f_star = 0.0;
  }

 protected:
  double F(const double* x) override {
    return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2);
  }
  void GradF(const double* x, double* g) override {
    g[0] = -400 * x[0] * (x[1] - x[0] * x[0]) - 2 * (1 - x[0]);
    g[1] = 200 * (x[1] - x[0] * x[0]);
  }
  void Hess(const double* x, double s, const double*, double* h) override {
    h[0] = s * (1200 * x[0] * x[0] - 400 * x[1] + 2);
    h[1] = h[2] = s * (-400 * x[0]);
    h[3] = s * 200;
  }
};

// min |x - a|^2, a = (1, 2, 3), s.t. x1 + x2 + x3 = 3, x1 - x2 = 0: the
// projection of a onto the affine set, x* = a - A^T (A A^T)^{-1} (A a - b)
// = (0.5, 0.5, 2), f* = 3.5.
class EqualityQp final : public SmallNlp {
 public:
  EqualityQp() : SmallNlp(3, 2) {
    x0_ = {0.0, 0.0, 0.0};
    gl_ = gu_ = {3.0, 0.0};
    x_star = {0.5, 0.5, 2.0};
    f_star = 3.5;
  }

 protected:
  double F(const double* x) override {
    return std::pow(x[0] - 1, 2) + std::pow(x[1] - 2, 2) +
           std::pow(x[2] - 3, 2);
  }
  void GradF(const double* x, double* g) override {
    g[0] = 2 * (x[0] - 1);
    g[1] = 2 * (x[1] - 2);
    g[2] = 2 * (x[2] - 3);
  }
  void G(const double* x, double* g) override {
    g[0] = x[0] + x[1] + x[2];
    g[1] = x[0] - x[1];
  }
  void Jac(const double*, double* v) override {
    const double j[] = {1, 1, 1, 1, -1, 0};
    std::copy(j, j + 6, v);
  }
  void Hess(const double*, double s, const double*, double* h) override {
    h[0] = h[4] = h[8] = 2 * s;
  }
};

// min (x1 - 2)^2 + (x2 - 2)^2 s.t. x1^2 + x2^2 <= 2, x1 + x2 >= 1 (a lower
// side, inactive), 0 <= x1 <= 0.5 (active), 0 <= x2 <= 10. KKT: x* = (0.5,
// sqrt(1.75)), the disk's multiplier (2 - x2*) / x2* > 0 and the bound's
// 3 - lambda > 0.
class DiskWithBound final : public SmallNlp {
 public:
  DiskWithBound() : SmallNlp(2, 2) {
    x0_ = {0.25, 1.0};
    zl_ = {0.0, 0.0};
    zu_ = {0.5, 10.0};
    gl_ = {-kInfinity, 1.0};
    gu_ = {2.0, kInfinity};
    x_star = {0.5, std::sqrt(1.75)};
    f_star = 2.25 + std::pow(std::sqrt(1.75) - 2, 2);
  }

 protected:
  double F(const double* x) override {
    return std::pow(x[0] - 2, 2) + std::pow(x[1] - 2, 2);
  }
  void GradF(const double* x, double* g) override {
    g[0] = 2 * (x[0] - 2);
    g[1] = 2 * (x[1] - 2);
  }
  void G(const double* x, double* g) override {
    g[0] = x[0] * x[0] + x[1] * x[1];
    g[1] = x[0] + x[1];
  }
  void Jac(const double* x, double* v) override {
    v[0] = 2 * x[0];
    v[1] = 2 * x[1];
    v[2] = 1;
    v[3] = 1;
  }
  void Hess(const double*, double s, const double* l, double* h) override {
    h[0] = h[3] = 2 * s + 2 * l[0];
  }
};

// Hock and Schittkowski problem 71 (the Ipopt tutorial's example): an
// inequality, an equality and active bounds. x* = (1, 4.74299963,
// 3.82114998, 1.37940829), f* = 17.0140173 (Ipopt documentation; 9 digits).
class Hs071 final : public SmallNlp {
 public:
  Hs071() : SmallNlp(4, 2) {
    x0_ = {1, 5, 5, 1};
    zl_ = {1, 1, 1, 1};
    zu_ = {5, 5, 5, 5};
    gl_ = {25, 40};
    gu_ = {kInfinity, 40};
    x_star = {1.0, 4.74299963, 3.82114998, 1.37940829};
    f_star = 17.0140173;
  }

 protected:
  double F(const double* x) override {
    return x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
  }
  void GradF(const double* x, double* g) override {
    g[0] = x[0] * x[3] + x[3] * (x[0] + x[1] + x[2]);
    g[1] = x[0] * x[3];
    g[2] = x[0] * x[3] + 1;
    g[3] = x[0] * (x[0] + x[1] + x[2]);
  }
  void G(const double* x, double* g) override {
    g[0] = x[0] * x[1] * x[2] * x[3];
    g[1] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
  }
  void Jac(const double* x, double* v) override {
    v[0] = x[1] * x[2] * x[3];
    v[1] = x[0] * x[2] * x[3];
    v[2] = x[0] * x[1] * x[3];
    v[3] = x[0] * x[1] * x[2];
    for (int j = 0; j < 4; ++j) v[4 + j] = 2 * x[j];
  }
  void Hess(const double* x, double s, const double* l, double* h) override {
    auto set = [&](int r, int c, double v) {
      h[r * 4 + c] += v;
      if (r != c) h[c * 4 + r] += v;
    };
    set(0, 0, s * 2 * x[3]);
    set(1, 0, s * x[3]);
    set(2, 0, s * x[3]);
    set(3, 0, s * (2 * x[0] + x[1] + x[2]));
    set(3, 1, s * x[0]);
    set(3, 2, s * x[0]);
    set(1, 0, l[0] * x[2] * x[3]);
    set(2, 0, l[0] * x[1] * x[3]);
    set(3, 0, l[0] * x[1] * x[2]);
    set(2, 1, l[0] * x[0] * x[3]);
    set(3, 1, l[0] * x[0] * x[2]);
    set(3, 2, l[0] * x[0] * x[1]);
    for (int j = 0; j < 4; ++j) set(j, j, l[1] * 2);
  }
};

// min x1^2 + x2^2 s.t. x1 + x2 >= 2 and x1^2 + x2^2 <= 1: the line is
// sqrt(2) from the origin, outside the unit disk. No solution.
class Infeasible final : public SmallNlp {
 public:
  Infeasible() : SmallNlp(2, 2) {
    x0_ = {0.0, 0.0};
    gl_ = {2.0, -kInfinity};
    gu_ = {kInfinity, 1.0};
  }

 protected:
  double F(const double* x) override { return x[0] * x[0] + x[1] * x[1]; }
  void GradF(const double* x, double* g) override {
    g[0] = 2 * x[0];
    g[1] = 2 * x[1];
  }
  void G(const double* x, double* g) override {
    g[0] = x[0] + x[1];
    g[1] = x[0] * x[0] + x[1] * x[1];
  }
  void Jac(const double* x, double* v) override {
    v[0] = v[1] = 1;
    v[2] = 2 * x[0];
    v[3] = 2 * x[1];
  }
  void Hess(const double*, double s, const double* l, double* h) override {
    h[0] = h[3] = 2 * s + 2 * l[1];
  }
};

// sum_i (x_i - log x_i), x* = (1, 1), f* = 2, evaluated only on (0, 5)^2:
// elsewhere every evaluation returns kEvalError (as NaN from log would).
// From (3, 0.1) a full Newton step (2x - x^2 = -3 for x1) and a unit
// gradient step (x2 = 9.1) both leave the domain.
class NanOutside final : public SmallNlp {
 public:
  NanOutside() : SmallNlp(2, 0) {
    x0_ = {3.0, 0.1};
    x_star = {1.0, 1.0};
    f_star = 2.0;
  }
  int eval_errors = 0;

 protected:
  EvalStatus Domain(const double* x) override {
    for (int j = 0; j < 2; ++j) {
      if (!(x[j] > 0 && x[j] < 5)) {
        ++eval_errors;
        error_ = "log of a point outside (0, 5): NaN";
        return EvalStatus::kEvalError;
      }
    }
    return EvalStatus::kOk;
  }
  double F(const double* x) override {
    return x[0] - std::log(x[0]) + x[1] - std::log(x[1]);
  }
  void GradF(const double* x, double* g) override {
    g[0] = 1 - 1 / x[0];
    g[1] = 1 - 1 / x[1];
  }
  void Hess(const double* x, double s, const double*, double* h) override {
    h[0] = s / (x[0] * x[0]);
    h[3] = s / (x[1] * x[1]);
  }
};

// The equality QP whose evaluations fail fatally (a plugin bug) from the
// fourth on.
class FatalAfterThree final : public SmallNlp {
 public:
  FatalAfterThree() : SmallNlp(3, 2) {
    x0_ = {0.0, 0.0, 0.0};
    gl_ = gu_ = {3.0, 0.0};
  }

 protected:
  EvalStatus Domain(const double*) override {
    if (++count_ <= 3) return EvalStatus::kOk;
    error_ = "deliberate fatal failure";
    return EvalStatus::kFatal;
  }
  double F(const double* x) override { return x[0] * x[0] + x[1] + x[2]; }
  void GradF(const double* x, double* g) override {
    g[0] = 2 * x[0];
    g[1] = g[2] = 1;
  }
  void G(const double* x, double* g) override {
    g[0] = x[0] + x[1] + x[2];
    g[1] = x[0] - x[1];
  }
  void Jac(const double*, double* v) override {
    const double j[] = {1, 1, 1, 1, -1, 0};
    std::copy(j, j + 6, v);
  }
  void Hess(const double*, double s, const double*, double* h) override {
    h[0] = 2 * s;
  }
  int count_ = 0;
};

// One solver configuration: a plugin and its option overrides.
struct Variant {
  std::string solver;
  host::OptionList options;
  std::string label;
};

void PrintTo(const Variant& v, std::ostream* os) { *os << v.label; }

std::vector<Variant> Variants() {
  std::vector<Variant> v;
  for (const auto& p : BuildRegistry().plugins()) {
    if (p.kind != PluginKind::kSolver) continue;
    if (p.name == "nlopt") {
      for (const char* alg : {"LD_SLSQP", "LD_MMA", "LD_CCSAQ", "AUGLAG",
                              "LN_COBYLA", "LD_LBFGS"}) {
        v.push_back({p.name, {{"algorithm", alg}}, p.name + "_" + alg});
      }
    } else if (p.name == "gradient-descent") {
      v.push_back({p.name, {}, p.name});
      v.push_back(
          {p.name, {{"step_rule", "barzilai-borwein"}}, "gradient_descent_bb"});
    } else if (p.name == "newton") {
      v.push_back({p.name, {}, "newton_exact"});
      v.push_back({p.name, {{"hessian", "gauss-newton"}}, "newton_gn"});
    } else {
      v.push_back({p.name, {}, p.name});
    }
  }
  for (Variant& x : v) {
    for (char& c : x.label) {
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    }
  }
  return v;
}

SolveSettings CellSettings() {
  SolveSettings s;
  s.max_iterations = 100000;
  s.max_wall_time = 5.0;
  return s;
}

class Conformance : public ::testing::TestWithParam<Variant> {
 protected:
  SolveResult Run(Nlp& nlp, const SolveSettings& settings = CellSettings()) {
    const Variant& v = GetParam();
    auto solver = host::Registry::Create<Solver>(
        BuildRegistry().Require(PluginKind::kSolver, v.solver), v.options);
    SolveResult r;
    // Solve is noexcept: an exception would terminate the test binary.
    solver->Solve(nlp, settings, &r);
    return r;
  }

  // Solved: the point and objective are the known ones, |z - x*|_inf <=
  // x_tol and |f - f*| <= f_tol (1 + |f*|). Acceptable (converged to looser
  // tolerances only): the point is feasible to 1e-6 and does not beat the
  // optimum, f >= f* - f_tol (1 + |f*|). Any other status fails the cell
  // unless it is a known limitation below.
  void ExpectSolution(SmallNlp& nlp, const std::string& problem, double x_tol,
                      double f_tol) {
    SolveResult r = Run(nlp);
    const std::string what =
        std::string(SolveStatusName(r.status)) + ": " + r.native_message;
    if (r.status == SolveStatus::kSkipped) GTEST_SKIP() << r.native_message;
    EXPECT_FALSE(r.settings.empty()) << "settings are recorded";
    ASSERT_EQ(r.z.size(), nlp.x_star.size()) << what;
    double f = NAN;
    ASSERT_EQ(nlp.EvalF(r.z.data(), &f), EvalStatus::kOk);
    const double f_slack = f_tol * (1 + std::abs(nlp.f_star));
    if (r.status == SolveStatus::kSolved) {
      for (size_t j = 0; j < r.z.size(); ++j) {
        EXPECT_NEAR(r.z[j], nlp.x_star[j], x_tol)
            << "component " << j << "; " << what;
      }
      EXPECT_NEAR(f, nlp.f_star, f_slack) << what;
    } else if (r.status == SolveStatus::kAcceptable) {
      EXPECT_LE(nlp.Violation(r.z), 1e-6) << what;
      EXPECT_GE(f, nlp.f_star - f_slack) << what;
    } else {
      const std::string why = KnownLimitation(GetParam().label, problem);
      if (!why.empty())
        GTEST_SKIP() << "known limitation: " << why << "; " << what;
      ADD_FAILURE() << what;
    }
  }

  // Cells where an algorithm fails honestly (a non-success status) for a
  // reason of the algorithm, not of the adapter.
  static std::string KnownLimitation(const std::string& label,
                                     const std::string& problem) {
    if (label == "nlopt_LN_COBYLA" && problem == "hs071") {
      return "COBYLA's linear models stall on HS071's curved equality "
             "constraint (NLopt 2.7.1 reaches maxeval)";
    }
    return "";
  }
};

// Tolerances: optimality 1e-8 on the gradient; with Rosenbrock's smallest
// Hessian eigenvalue about 0.4 at x*, |x - x*| ~ 2.5e-8 for a point that
// meets it. 1e-5 leaves room for the solvers whose tests are on the change
// of f (NLopt), never for a wrong answer.
TEST_P(Conformance, RosenbrockUnconstrained) {
  Rosenbrock nlp;
  ExpectSolution(nlp, "rosenbrock", 1e-5, 1e-9);
}

TEST_P(Conformance, EqualityConstrainedQuadratic) {
  EqualityQp nlp;
  ExpectSolution(nlp, "equality_qp", 1e-6, 1e-8);
}

TEST_P(Conformance, InequalitiesWithActiveBound) {
  DiskWithBound nlp;
  ExpectSolution(nlp, "disk", 1e-6, 1e-8);
}

// The reference has 9 significant digits.
TEST_P(Conformance, Hs071MixedWithActiveBounds) {
  Hs071 nlp;
  ExpectSolution(nlp, "hs071", 1e-6, 1e-8);
}

TEST_P(Conformance, InfeasibleIsNeverSolved) {
  Infeasible nlp;
  SolveResult r = Run(nlp);
  if (r.status == SolveStatus::kSkipped) GTEST_SKIP() << r.native_message;
  EXPECT_NE(r.status, SolveStatus::kSolved) << r.native_message;
  EXPECT_NE(r.status, SolveStatus::kAcceptable) << r.native_message;
  EXPECT_NE(r.status, SolveStatus::kError) << r.native_message;
}

TEST_P(Conformance, EvaluationErrorGivesAnHonestStatus) {
  NanOutside nlp;
  SolveResult r = Run(nlp);
  if (r.status == SolveStatus::kSkipped) GTEST_SKIP() << r.native_message;
  // (nlp.eval_errors is 0 for the cautious algorithms, MMA, which never
  // step out of the domain; the status must be honest either way.)
  EXPECT_TRUE(r.status == SolveStatus::kSolved ||
              r.status == SolveStatus::kAcceptable ||
              r.status == SolveStatus::kEvalError)
      << SolveStatusName(r.status) << ": " << r.native_message;
  if (r.status == SolveStatus::kSolved ||
      r.status == SolveStatus::kAcceptable) {
    ASSERT_EQ(r.z.size(), 2u);
    EXPECT_NEAR(r.z[0], 1.0, 1e-5);
    EXPECT_NEAR(r.z[1], 1.0, 1e-5);
  }
}

TEST_P(Conformance, FatalEvaluationIsAnError) {
  FatalAfterThree nlp;
  SolveResult r = Run(nlp);
  if (r.status == SolveStatus::kSkipped) GTEST_SKIP() << r.native_message;
  EXPECT_EQ(r.status, SolveStatus::kError) << r.native_message;
  EXPECT_NE(r.native_message.find("deliberate fatal failure"),
            std::string::npos)
      << r.native_message;
}

INSTANTIATE_TEST_SUITE_P(AllSolvers, Conformance,
                         ::testing::ValuesIn(Variants()),
                         [](const auto& info) { return info.param.label; });

// Option error paths: the host rejects bad values before anything runs,
// and the factories reject inconsistent ones, each naming the culprit.
std::string UsageMessage(const std::string& solver,
                         const host::OptionList& options) {
  try {
    host::Registry::ResolveOptions(
        BuildRegistry().Require(PluginKind::kSolver, solver), options);
  } catch (const host::UsageError& e) {
    return e.what();
  }
  return "";
}

std::string FactoryMessage(const std::string& solver,
                           const host::OptionList& options) {
  try {
    host::Registry::Create<Solver>(
        BuildRegistry().Require(PluginKind::kSolver, solver), options);
  } catch (const host::PluginError& e) {
    return e.what();
  }
  return "";
}

TEST(SolverOptions, UnknownNloptAlgorithmIsNamed) {
  if (!BuildRegistry().Find(PluginKind::kSolver, "nlopt")) GTEST_SKIP();
  const std::string m = UsageMessage("nlopt", {{"algorithm", "LD_SLSQPP"}});
  EXPECT_NE(m.find("'LD_SLSQPP'"), std::string::npos) << m;
  EXPECT_NE(m.find("algorithm"), std::string::npos) << m;
  EXPECT_NE(m.find("'LD_SLSQP'"), std::string::npos)
      << "lists the known: " << m;
}

TEST(SolverOptions, GlobalLocalAlgorithmIsRejected) {
  if (!BuildRegistry().Find(PluginKind::kSolver, "nlopt")) GTEST_SKIP();
  const std::string m =
      FactoryMessage("nlopt", {{"local_algorithm", "GN_DIRECT"}});
  EXPECT_NE(m.find("local_algorithm 'GN_DIRECT' is not a local"),
            std::string::npos)
      << m;
}

TEST(SolverOptions, InHouseSolversCheckTheirOptions) {
  if (!BuildRegistry().Find(PluginKind::kSolver, "newton")) GTEST_SKIP();
  EXPECT_NE(UsageMessage("newton", {{"hessian", "bfgs"}}).find("'bfgs'"),
            std::string::npos);
  // Each option's interval is declared, so the host refuses a value out of
  // it before the plugin exists (at suite load, at solve).
  EXPECT_NE(UsageMessage("newton", {{"penalty_growth", "1"}})
                .find("value 1 out of range for option 'penalty_growth': "
                      "must be above 1"),
            std::string::npos);
  EXPECT_NE(UsageMessage("gradient-descent", {{"armijo_c1", "2"}})
                .find("must be in (0, 1)"),
            std::string::npos);
  // Newton narrows the shared line search's c1 below 1/2.
  EXPECT_NE(UsageMessage("newton", {{"armijo_c1", "0.5"}})
                .find("must be in (0, 0.5)"),
            std::string::npos);
  EXPECT_NE(UsageMessage("gradient-descent", {{"backtracking_factor", "1"}})
                .find("must be in (0, 1)"),
            std::string::npos);
  // What relates two options stays the plugin's check.
  EXPECT_NE(FactoryMessage("newton", {{"initial_penalty", "1e11"}})
                .find("max_penalty must be at least initial_penalty"),
            std::string::npos);
}

// The tolerance spec is recorded with what each solver made of it.
TEST(SolverSettings, TolerancesAreRecorded) {
  for (const char* name : {"nlopt", "newton", "gradient-descent"}) {
    const auto* rec = BuildRegistry().Find(PluginKind::kSolver, name);
    if (rec == nullptr) continue;
    auto solver = host::Registry::Create<Solver>(*rec, {});
    EqualityQp nlp;
    SolveSettings s;
    s.feasibility_tolerance = 3e-7;
    SolveResult r;
    solver->Solve(nlp, s, &r);
    bool found = false;
    for (const auto& [k, v] : r.settings) {
      if ((k == "feasibility_tolerance" || k == "nlopt.constraint_tol") &&
          v == "2.9999999999999999e-07") {
        found = true;
      }
    }
    EXPECT_TRUE(found) << name;
  }
}

// Through the host: the size limit becomes skipped with the reason, and a
// solver that says solved at a point the harness measures infeasible is
// flagged.
TEST(SolverHost, NloptSizeLimitIsASkip) {
  const auto* rec = BuildRegistry().Find(PluginKind::kSolver, "nlopt");
  if (rec == nullptr) GTEST_SKIP();
  host::RunSpec spec;
  spec.problem = "cartpole";
  spec.transcription = "hermite-simpson";
  spec.solver = "nlopt";
  spec.intervals = 250;  // (2 N + 1) 5 = 2505 variables.
  host::RunResult r = host::RunOne(BuildRegistry(), spec);
  EXPECT_EQ(r.status, SolveStatus::kSkipped);
  EXPECT_NE(r.native_message.find("accepts at most " +
                                  std::to_string(rec->max_variables) +
                                  " variables; this NLP has 2505"),
            std::string::npos)
      << r.native_message;
}

TEST(SolverHost, SolvedButInfeasibleIsFlagged) {
  if (!BuildRegistry().Find(PluginKind::kSolver, "newton")) GTEST_SKIP();
  host::RunSpec spec;
  spec.problem = "double-integrator";
  spec.transcription = "hermite-simpson";
  spec.solver = "newton";
  // A loose feasibility tolerance: newton stops (solved, by that measure)
  // at a defect of about 1e-1, which the harness measures against 1e-6.
  spec.settings.feasibility_tolerance = 1e-2;
  spec.settings.optimality_tolerance = 1e-2;
  host::RunResult r = host::RunOne(BuildRegistry(), spec);
  EXPECT_EQ(r.status, SolveStatus::kSolved) << r.native_message;
  EXPECT_FALSE(r.metrics.feasible);
  EXPECT_NE(r.status_flag.find("reports solved but the harness measures"),
            std::string::npos)
      << r.status_flag;
}

}  // namespace
}  // namespace trajbench
