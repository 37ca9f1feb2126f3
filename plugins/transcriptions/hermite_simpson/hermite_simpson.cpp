// Hermite-Simpson direct collocation, separated form (Kelly 2017, section
// 4.2; Betts 2010, section 4.6.5; the lecture's "Direct collocation").
//
// Variables: the state and control at every knot and at every interval
// midpoint, z = (x_0, u_0, x_c0, u_c0, x_1, u_1, ..., x_N, u_N): 2N + 1
// points of w = nx + nu entries each, interleaved so that the Jacobian is
// banded. Per interval k, with h = t_{k+1} - t_k and f_p = f(t_p, x_p, u_p):
//
//   Simpson defect  x_{k+1} - x_k - h/6 (f_k + 4 f_c + f_{k+1}) = 0,
//   midpoint        x_c - (x_k + x_{k+1})/2 - h/8 (f_k - f_{k+1}) = 0,
//
// the second being the lecture's formula for the midpoint of the cubic
// Hermite interpolant. Path constraints hold at every point; bounds are
// variable bounds at every point; the running cost is integrated by
// Simpson's rule, sum_k h/6 (L_k + 4 L_c + L_{k+1}).
//
// Every point's variables enter the constraints and the objective only
// through functions of that point, so the Hessian of the Lagrangian is block
// diagonal: one dense w x w block per point, the Hessian of
// mu_p^T f_p + w_p L_p + nu_p^T c_p with weights collected from the
// multipliers of the adjacent intervals (Problem::PointHessian).
#include <algorithm>
#include <string>
#include <vector>

#include "trajbench/plugin.h"

namespace trajbench {
namespace {

class HermiteSimpsonNlp final : public TranscribedNlp {
 public:
  HermiteSimpsonNlp(const Problem& problem, const Grid& grid,
                    const Trajectory& guess)
      : problem_(problem), info_(problem.info()) {
    nx_ = info_.nx();
    nu_ = info_.nu();
    nc_ = info_.num_path;
    w_ = nx_ + nu_;
    nz_ = w_ + 1;
    N_ = grid.intervals();
    P_ = 2 * N_ + 1;
    const std::vector<double> knots =
        grid.Times(info_.initial_time, info_.final_time);
    t_.resize(P_);
    h_.resize(N_);
    for (int k = 0; k < N_; ++k) {
      h_[k] = knots[k + 1] - knots[k];
      t_[2 * k] = knots[k];
      t_[2 * k + 1] = knots[k] + 0.5 * h_[k];
    }
    t_[2 * N_] = knots[N_];
    // Simpson quadrature weight of each point.
    quad_.assign(P_, 0.0);
    for (int k = 0; k < N_; ++k) {
      quad_[2 * k] += h_[k] / 6;
      quad_[2 * k + 1] += 4 * h_[k] / 6;
      quad_[2 * k + 2] += h_[k] / 6;
    }
    dims_.n = P_ * w_;
    dims_.m = 2 * N_ * nx_ + P_ * nc_;
    dims_.nnz_jac = N_ * (3 * nx_ * w_ + 2 * nx_ * w_ + nx_) + P_ * nc_ * w_;
    dims_.nnz_hess = P_ * w_ * (w_ + 1) / 2;
    // Workspace: every buffer an evaluation touches.
    f_.resize(P_ * nx_);
    fjac_.resize(P_ * nx_ * nz_);
    grad_.resize(nz_);
    cjac_.resize(std::max(1, nc_ * nz_));
    hess_.resize(nz_ * nz_);
    thess_.resize((nx_ + 1) * (nx_ + 1));
    tgrad_.resize(nx_ + 1);
    mu_.resize(P_ * nx_);
    nu_w_.resize(std::max(1, nc_));
    // Initial point from the guess's own interpolant.
    z0_.resize(dims_.n);
    for (int p = 0; p < P_; ++p) {
      guess.State(t_[p], &z0_[p * w_]);
      guess.Control(t_[p], &z0_[p * w_ + nx_]);
    }
  }

  NlpDims dims() const noexcept override { return dims_; }

  void Bounds(double* zl, double* zu, double* gl,
              double* gu) const noexcept override {
    for (int p = 0; p < P_; ++p) {
      for (int i = 0; i < nx_; ++i) {
        double lo = info_.x_lower[i], hi = info_.x_upper[i];
        if (p == 0) {
          lo = std::max(lo, info_.x0_lower[i]);
          hi = std::min(hi, info_.x0_upper[i]);
        } else if (p == P_ - 1) {
          lo = std::max(lo, info_.xf_lower[i]);
          hi = std::min(hi, info_.xf_upper[i]);
        }
        zl[p * w_ + i] = lo;
        zu[p * w_ + i] = hi;
      }
      for (int j = 0; j < nu_; ++j) {
        zl[p * w_ + nx_ + j] = info_.u_lower[j];
        zu[p * w_ + nx_ + j] = info_.u_upper[j];
      }
    }
    const int defects = 2 * N_ * nx_;
    std::fill(gl, gl + defects, 0.0);
    std::fill(gu, gu + defects, 0.0);
    std::fill(gl + defects, gl + dims_.m, -kInfinity);
    std::fill(gu + defects, gu + dims_.m, 0.0);
  }

  void InitialPoint(double* z) const noexcept override {
    std::copy(z0_.begin(), z0_.end(), z);
  }

  void JacobianStructure(int* rows, int* cols) const noexcept override {
    int e = 0;
    auto block = [&](int row0, int point) {
      for (int r = 0; r < nx_; ++r) {
        for (int j = 0; j < w_; ++j) {
          rows[e] = row0 + r;
          cols[e] = point * w_ + j;
          ++e;
        }
      }
    };
    for (int k = 0; k < N_; ++k) {
      const int d = 2 * k * nx_, m = d + nx_;
      block(d, 2 * k);
      block(d, 2 * k + 1);
      block(d, 2 * k + 2);
      block(m, 2 * k);
      for (int r = 0; r < nx_; ++r) {  // d/dx_c of the midpoint rows: I.
        rows[e] = m + r;
        cols[e] = (2 * k + 1) * w_ + r;
        ++e;
      }
      block(m, 2 * k + 2);
    }
    for (int p = 0; p < P_; ++p) {
      for (int r = 0; r < nc_; ++r) {
        for (int j = 0; j < w_; ++j) {
          rows[e] = PathRow(p) + r;
          cols[e] = p * w_ + j;
          ++e;
        }
      }
    }
  }

  bool has_hessian() const noexcept override { return true; }

  void HessianStructure(int* rows, int* cols) const noexcept override {
    int e = 0;
    for (int p = 0; p < P_; ++p) {
      for (int r = 0; r < w_; ++r) {
        for (int c = 0; c <= r; ++c) {
          rows[e] = p * w_ + r;
          cols[e] = p * w_ + c;
          ++e;
        }
      }
    }
  }

  EvalStatus EvalF(const double* z, double* f) noexcept override {
    double sum = 0;
    for (int p = 0; p < P_; ++p) {
      double l;
      EvalStatus s = problem_.RunningCost(t_[p], X(z, p), U(z, p), &l, nullptr);
      if (s != EvalStatus::kOk) return Fail(s);
      sum += quad_[p] * l;
    }
    double phi;
    EvalStatus s =
        problem_.TerminalCost(t_[P_ - 1], X(z, P_ - 1), &phi, nullptr);
    if (s != EvalStatus::kOk) return Fail(s);
    *f = sum + phi;
    return EvalStatus::kOk;
  }

  EvalStatus EvalGradF(const double* z, double* g) noexcept override {
    for (int p = 0; p < P_; ++p) {
      double l;
      EvalStatus s =
          problem_.RunningCost(t_[p], X(z, p), U(z, p), &l, grad_.data());
      if (s != EvalStatus::kOk) return Fail(s);
      for (int j = 0; j < w_; ++j) g[p * w_ + j] = quad_[p] * grad_[j];
    }
    double phi;
    EvalStatus s =
        problem_.TerminalCost(t_[P_ - 1], X(z, P_ - 1), &phi, tgrad_.data());
    if (s != EvalStatus::kOk) return Fail(s);
    for (int i = 0; i < nx_; ++i) g[(P_ - 1) * w_ + i] += tgrad_[i];
    return EvalStatus::kOk;
  }

  EvalStatus EvalG(const double* z, double* g) noexcept override {
    EvalStatus s = EvalDynamics(z, false);
    if (s != EvalStatus::kOk) return s;
    for (int k = 0; k < N_; ++k) {
      const int a = 2 * k, c = 2 * k + 1, b = 2 * k + 2;
      const double h = h_[k];
      double* d = g + 2 * k * nx_;
      double* m = d + nx_;
      for (int i = 0; i < nx_; ++i) {
        d[i] =
            X(z, b)[i] - X(z, a)[i] - h / 6 * (F(a)[i] + 4 * F(c)[i] + F(b)[i]);
        m[i] = X(z, c)[i] - 0.5 * (X(z, a)[i] + X(z, b)[i]) -
               h / 8 * (F(a)[i] - F(b)[i]);
      }
    }
    for (int p = 0; p < P_ && nc_ > 0; ++p) {
      s = problem_.PathConstraints(t_[p], X(z, p), U(z, p), g + PathRow(p),
                                   nullptr);
      if (s != EvalStatus::kOk) return Fail(s);
    }
    return EvalStatus::kOk;
  }

  EvalStatus EvalJacobian(const double* z, double* v) noexcept override {
    EvalStatus s = EvalDynamics(z, true);
    if (s != EvalStatus::kOk) return s;
    int e = 0;
    // One nx x w block: scale * df_p/dz_p + diag * [I 0].
    auto block = [&](int p, double scale, double diag) {
      const double* J = &fjac_[p * nx_ * nz_];
      for (int r = 0; r < nx_; ++r) {
        for (int j = 0; j < w_; ++j) {
          v[e++] = scale * J[r * nz_ + j] + (j == r ? diag : 0.0);
        }
      }
    };
    for (int k = 0; k < N_; ++k) {
      const int a = 2 * k, c = 2 * k + 1, b = 2 * k + 2;
      const double h = h_[k];
      block(a, -h / 6, -1.0);
      block(c, -4 * h / 6, 0.0);
      block(b, -h / 6, 1.0);
      block(a, -h / 8, -0.5);
      for (int r = 0; r < nx_; ++r) v[e++] = 1.0;
      block(b, h / 8, -0.5);
    }
    for (int p = 0; p < P_ && nc_ > 0; ++p) {
      s = problem_.PathConstraints(t_[p], X(z, p), U(z, p), nu_w_.data(),
                                   cjac_.data());
      if (s != EvalStatus::kOk) return Fail(s);
      for (int r = 0; r < nc_; ++r) {
        for (int j = 0; j < w_; ++j) v[e++] = cjac_[r * nz_ + j];
      }
    }
    return EvalStatus::kOk;
  }

  EvalStatus EvalHessian(const double* z, double sigma, const double* lambda,
                         double* v) noexcept override {
    // Weights on f_p from the multipliers of the defect (lD) and midpoint
    // (lM) rows: d/df_a: -h/6 lD - h/8 lM; d/df_c: -4h/6 lD;
    // d/df_b: -h/6 lD + h/8 lM.
    std::fill(mu_.begin(), mu_.end(), 0.0);
    for (int k = 0; k < N_; ++k) {
      const double h = h_[k];
      const double* lD = lambda + 2 * k * nx_;
      const double* lM = lD + nx_;
      for (int i = 0; i < nx_; ++i) {
        mu_[2 * k * nx_ + i] += -h / 6 * lD[i] - h / 8 * lM[i];
        mu_[(2 * k + 1) * nx_ + i] += -4 * h / 6 * lD[i];
        mu_[(2 * k + 2) * nx_ + i] += -h / 6 * lD[i] + h / 8 * lM[i];
      }
    }
    int e = 0;
    for (int p = 0; p < P_; ++p) {
      EvalStatus s = problem_.PointHessian(
          t_[p], X(z, p), U(z, p), &mu_[p * nx_], sigma * quad_[p],
          nc_ > 0 ? lambda + PathRow(p) : nullptr, hess_.data());
      if (s != EvalStatus::kOk) return Fail(s);
      if (p == P_ - 1) {
        s = problem_.TerminalHessian(t_[p], X(z, p), sigma, thess_.data());
        if (s != EvalStatus::kOk) return Fail(s);
        for (int r = 0; r < nx_; ++r) {
          for (int c = 0; c < nx_; ++c) {
            hess_[c * nz_ + r] += thess_[c * (nx_ + 1) + r];
          }
        }
      }
      for (int r = 0; r < w_; ++r) {
        for (int c = 0; c <= r; ++c) v[e++] = hess_[c * nz_ + r];
      }
    }
    return EvalStatus::kOk;
  }

  const char* last_error() const noexcept override { return error_.c_str(); }

  EvalStatus ToTrajectory(const double* z,
                          Trajectory* out) const noexcept override {
    try {
      Trajectory& tr = *out;
      tr = Trajectory{};
      tr.nx = nx_;
      tr.nu = nu_;
      tr.state_interpolation = StateInterpolation::kCubicHermite;
      tr.control_interpolation = ControlInterpolation::kQuadraticMidpoint;
      tr.t.resize(N_ + 1);
      tr.x.resize((N_ + 1) * nx_);
      tr.u.resize((N_ + 1) * nu_);
      tr.xdot.resize((N_ + 1) * nx_);
      tr.u_mid.resize(N_ * nu_);
      for (int k = 0; k <= N_; ++k) {
        const int p = 2 * k;
        tr.t[k] = t_[p];
        std::copy(X(z, p), X(z, p) + nx_, &tr.x[k * nx_]);
        std::copy(U(z, p), U(z, p) + nu_, &tr.u[k * nu_]);
        EvalStatus s = problem_.Dynamics(t_[p], X(z, p), U(z, p),
                                         &tr.xdot[k * nx_], nullptr);
        if (s != EvalStatus::kOk) {
          error_ = problem_.last_error();
          return s;
        }
        if (k < N_) {
          std::copy(U(z, p + 1), U(z, p + 1) + nu_, &tr.u_mid[k * nu_]);
          tr.constraint_times.push_back(t_[p + 1]);
        }
      }
      return EvalStatus::kOk;
    } catch (const std::exception& e) {
      error_ = e.what();
      return EvalStatus::kFatal;
    }
  }

 private:
  const double* X(const double* z, int p) const { return z + p * w_; }
  const double* U(const double* z, int p) const { return z + p * w_ + nx_; }
  const double* F(int p) const { return &f_[p * nx_]; }
  int PathRow(int p) const { return 2 * N_ * nx_ + p * nc_; }

  // f (and df/dz) at every point into the workspace.
  EvalStatus EvalDynamics(const double* z, bool jacobian) {
    for (int p = 0; p < P_; ++p) {
      EvalStatus s =
          problem_.Dynamics(t_[p], X(z, p), U(z, p), &f_[p * nx_],
                            jacobian ? &fjac_[p * nx_ * nz_] : nullptr);
      if (s != EvalStatus::kOk) return Fail(s);
    }
    return EvalStatus::kOk;
  }

  EvalStatus Fail(EvalStatus s) {
    error_ = problem_.last_error();
    return s;
  }

  const Problem& problem_;
  const ProblemInfo& info_;
  int nx_, nu_, nc_, w_, nz_, N_, P_;
  NlpDims dims_;
  std::vector<double> t_, h_, quad_, z0_;
  // Workspace.
  std::vector<double> f_, fjac_, grad_, cjac_, hess_, thess_, tgrad_, mu_,
      nu_w_;
  mutable std::string error_;
};

class HermiteSimpson final : public TranscriptionBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "hermite-simpson";
    m.version = "1.0";
    m.description =
        "Hermite-Simpson collocation, separated form (Kelly 2017 s.4.2); "
        "cubic Hermite state, quadratic control; exact sparse Hessian";
    m.capabilities =
        kSupportsPathConstraints | kSupportsBounds | kProvidesHessian;
    return m;
  }
  explicit HermiteSimpson(const Options&) {}

 protected:
  std::unique_ptr<TranscribedNlp> DoTranscribe(
      const Problem& problem, const Grid& grid,
      const Trajectory& guess) override {
    std::string bad = grid.Validate();
    if (bad.empty()) bad = guess.Validate();
    if (!bad.empty()) throw std::invalid_argument(bad);
    if (problem.info().free_final_time) {
      throw std::invalid_argument(
          "hermite-simpson: free final time is not supported yet");
    }
    return std::make_unique<HermiteSimpsonNlp>(problem, grid, guess);
  }
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::HermiteSimpson);
