// Multiple shooting (Bock and Plitt 1984: direct shooting with the horizon
// split into segments): the states at the segment starts
// and the controls at the knots are the variables, z = (x_0, u_0, ..., x_N,
// u_N) (then t_f if free); each segment is simulated from its own x_k with
// the control linear from u_k to u_{k+1}, M substeps of the chosen
// integrator, and the continuity conditions
//
//   x_{k+1} - Phi_k(x_k, u_k, u_{k+1}, S) = 0
//
// tie them together. The running cost is integrated with the same stages.
// Path constraints and bounds hold at the knots. Jacobians are exact: the
// sensitivities of Phi_k through every stage (../common/integrator.h).
//
// Hessian: exact. The Lagrangian is
//   obj_factor (sum_k cost_k(q_k) + Phi(t_f, x_N))
//     + sum_k lambda_k^T (x_{k+1} - Phi_k(q_k)) + sum_k nu_k^T c(t_k, x_k,
//     u_k),
// q_k = (x_k, u_k, u_{k+1}, S); the continuity rows are linear in x_{k+1},
// so segment k contributes the Hessian in q_k of
// -lambda_k^T Phi_k + obj_factor cost_k (the integrator's second-order
// adjoint, SegmentIntegrator::Hessian), the path constraints their point
// Hessians at the knots (t_k = t_0 + tau_k S: the t derivatives scale by
// tau_k), and the terminal cost its Hessian in (x_N, t_f). The structure is
// the union of the dense blocks (x_k, u_k, u_{k+1}, t_f) and (x_N, u_N, t_f),
// fixed at construction.
#include <cstring>
#include <map>

#include "shooting_common.h"
#include "trajbench/plugin.h"
#include "trajbench/stage_view.h"

namespace trajbench {
namespace {

using shooting::SegmentIntegrator;
using shooting::SegmentOutput;
using shooting::ShootingConfig;

class MultipleShootingNlp final : public TranscribedNlp {
 public:
  MultipleShootingNlp(const Problem& problem, const Grid& grid,
                      const Trajectory& guess, const ShootingConfig& config)
      : problem_(problem),
        info_(problem.info()),
        config_(config),
        tau_(grid.tau),
        integrator_(problem, config.method, config.substeps,
                    config.newton_tolerance, config.newton_max_iterations,
                    problem.info().free_final_time) {
    nx_ = info_.nx();
    nu_ = info_.nu();
    nc_ = info_.num_path;
    w_ = nx_ + nu_;
    N_ = grid.intervals();
    free_ = info_.free_final_time;
    t0_ = info_.initial_time;
    dims_.n = (N_ + 1) * w_ + (free_ ? 1 : 0);
    dims_.m = N_ * nx_ + (N_ + 1) * nc_;
    dims_.nnz_jac = N_ * nx_ * (w_ + 1 + nu_ + (free_ ? 1 : 0)) +
                    (N_ + 1) * nc_ * (w_ + (free_ ? 1 : 0));
    BuildHessianStructure();
    segments_.resize(N_);
    for (SegmentOutput& seg : segments_) integrator_.Prepare(&seg);
    integrator_.Prepare(&dynamics_segment_);
    z0_.assign(dims_.n, 0.0);
    const double g0 = guess.initial_time(), gspan = guess.final_time() - g0;
    for (int k = 0; k <= N_; ++k) {
      guess.State(g0 + tau_[k] * gspan, &z0_[k * w_]);
      guess.Control(g0 + tau_[k] * gspan, &z0_[k * w_ + nx_]);
    }
    if (free_) z0_[T()] = guess.final_time();
    c_.resize(std::max(1, nc_));
    cjac_.resize(std::max(1, nc_ * (w_ + 1)));
    tg_.resize(nx_ + 1);
    last_z_.assign(dims_.n, NAN);
    const int nq = integrator_.nq();
    hseg_.setZero(nq, nq);
    hknot_.setZero(w_ + 1, w_ + 1);
    ph_.resize((w_ + 1) * (w_ + 1));
    th_.resize((nx_ + 1) * (nx_ + 1));
    weight_.resize(nx_);
    zero_mu_.assign(nx_, 0.0);
  }

  NlpDims dims() const noexcept override { return dims_; }

  void Bounds(double* zl, double* zu, double* gl,
              double* gu) const noexcept override {
    for (int k = 0; k <= N_; ++k) {
      for (int i = 0; i < nx_; ++i) {
        PointStateBounds(info_, i, k == 0, k == N_, &zl[k * w_ + i],
                         &zu[k * w_ + i]);
      }
      for (int j = 0; j < nu_; ++j) {
        zl[k * w_ + nx_ + j] = info_.u_lower[j];
        zu[k * w_ + nx_ + j] = info_.u_upper[j];
      }
    }
    if (free_) {
      zl[T()] = info_.final_time_min;
      zu[T()] = info_.final_time_max;
    }
    std::fill(gl, gl + N_ * nx_, 0.0);
    std::fill(gu, gu + N_ * nx_, 0.0);
    std::fill(gl + N_ * nx_, gl + dims_.m, -kInfinity);
    std::fill(gu + N_ * nx_, gu + dims_.m, 0.0);
  }

  void InitialPoint(double* z) const noexcept override {
    std::copy(z0_.begin(), z0_.end(), z);
  }

  void JacobianStructure(int* rows, int* cols) const noexcept override {
    int e = 0;
    for (int k = 0; k < N_; ++k) {
      for (int i = 0; i < nx_; ++i) {
        // d/d(x_k, u_k), then x_{k+1}'s own entry (the identity: these
        // rows are explicit dynamics, StageView), then d/du_{k+1}.
        for (int j = 0; j < w_; ++j) {
          rows[e] = k * nx_ + i;
          cols[e++] = k * w_ + j;
        }
        rows[e] = k * nx_ + i;
        cols[e++] = (k + 1) * w_ + i;
        for (int j = 0; j < nu_; ++j) {
          rows[e] = k * nx_ + i;
          cols[e++] = (k + 1) * w_ + nx_ + j;
        }
        if (free_) {
          rows[e] = k * nx_ + i;
          cols[e++] = T();
        }
      }
    }
    for (int k = 0; k <= N_; ++k) {
      for (int r = 0; r < nc_; ++r) {
        for (int j = 0; j < w_; ++j) {
          rows[e] = PathRow(k) + r;
          cols[e++] = k * w_ + j;
        }
        if (free_) {
          rows[e] = PathRow(k) + r;
          cols[e++] = T();
        }
      }
    }
  }

  bool has_hessian() const noexcept override { return true; }
  void HessianStructure(int* rows, int* cols) const noexcept override {
    std::copy(hess_rows_.begin(), hess_rows_.end(), rows);
    std::copy(hess_cols_.begin(), hess_cols_.end(), cols);
  }

  EvalStatus EvalF(const double* z, double* f) noexcept override {
    EvalStatus s = Simulate(z, false);
    if (s != EvalStatus::kOk) return s;
    double sum = 0;
    for (const SegmentOutput& seg : segments_) sum += seg.cost;
    double phi;
    s = problem_.TerminalCost(t0_ + Span(z), z + N_ * w_, &phi, nullptr);
    if (s != EvalStatus::kOk) return Fail(s);
    *f = sum + phi;
    return EvalStatus::kOk;
  }

  EvalStatus EvalGradF(const double* z, double* g) noexcept override {
    EvalStatus s = Simulate(z, true);
    if (s != EvalStatus::kOk) return s;
    std::fill(g, g + dims_.n, 0.0);
    for (int k = 0; k < N_; ++k) {
      const Eigen::RowVectorXd& d = segments_[k].dcost;
      for (int i = 0; i < nx_; ++i) g[k * w_ + i] += d(i);
      for (int j = 0; j < nu_; ++j) {
        g[k * w_ + nx_ + j] += d(nx_ + j);
        g[(k + 1) * w_ + nx_ + j] += d(nx_ + nu_ + j);
      }
      if (free_) g[T()] += d(nx_ + 2 * nu_);
    }
    double phi;
    s = problem_.TerminalCost(t0_ + Span(z), z + N_ * w_, &phi, tg_.data());
    if (s != EvalStatus::kOk) return Fail(s);
    for (int i = 0; i < nx_; ++i) g[N_ * w_ + i] += tg_[i];
    if (free_) g[T()] += tg_[nx_];
    return EvalStatus::kOk;
  }

  EvalStatus EvalG(const double* z, double* g) noexcept override {
    EvalStatus s = Simulate(z, false);
    if (s != EvalStatus::kOk) return s;
    for (int k = 0; k < N_; ++k) {
      for (int i = 0; i < nx_; ++i) {
        g[k * nx_ + i] = z[(k + 1) * w_ + i] - segments_[k].x(i);
      }
    }
    for (int k = 0; k <= N_ && nc_ > 0; ++k) {
      s = problem_.PathConstraints(KnotTime(z, k), z + k * w_, z + k * w_ + nx_,
                                   g + PathRow(k), nullptr);
      if (s != EvalStatus::kOk) return Fail(s);
    }
    return EvalStatus::kOk;
  }

  // Phi_k alone, into its own segment so that the cache of Simulate stays
  // valid: the same integration as EvalG's, so x_next matches its defects.
  EvalStatus EvalDynamics(int k, const double* z,
                          double* x_next) noexcept override {
    if (k < 0 || k >= N_) {
      error_ = "EvalDynamics: stage " + std::to_string(k) + " is not in [0, " +
               std::to_string(N_) + ")";
      return EvalStatus::kFatal;
    }
    EvalStatus s = integrator_.Integrate(
        t0_, Span(z), tau_[k], tau_[k + 1], z + k * w_, z + k * w_ + nx_,
        z + (k + 1) * w_ + nx_, false, &dynamics_segment_, &error_);
    if (s != EvalStatus::kOk) return s;
    std::copy(dynamics_segment_.x.data(), dynamics_segment_.x.data() + nx_,
              x_next);
    return EvalStatus::kOk;
  }

  EvalStatus EvalJacobian(const double* z, double* v) noexcept override {
    EvalStatus s = Simulate(z, true);
    if (s != EvalStatus::kOk) return s;
    int e = 0;
    for (int k = 0; k < N_; ++k) {
      const Eigen::MatrixXd& D =
          segments_[k].dx;  // d Phi_k / d(x_k, u_k, u_k+1, S).
      for (int i = 0; i < nx_; ++i) {
        for (int j = 0; j < nx_; ++j) v[e++] = -D(i, j);
        for (int j = 0; j < nu_; ++j) v[e++] = -D(i, nx_ + j);
        v[e++] = 1.0;
        for (int j = 0; j < nu_; ++j) v[e++] = -D(i, nx_ + nu_ + j);
        if (free_) v[e++] = -D(i, nx_ + 2 * nu_);
      }
    }
    const int nz = w_ + 1;
    for (int k = 0; k <= N_; ++k) {
      if (nc_ == 0) break;
      s = problem_.PathConstraints(KnotTime(z, k), z + k * w_, z + k * w_ + nx_,
                                   c_.data(), cjac_.data());
      if (s != EvalStatus::kOk) return Fail(s);
      for (int r = 0; r < nc_; ++r) {
        for (int j = 0; j < w_; ++j) v[e++] = cjac_[r * nz + j];
        if (free_) v[e++] = tau_[k] * cjac_[r * nz + w_];
      }
    }
    return EvalStatus::kOk;
  }

  EvalStatus EvalHessian(const double* z, double obj_factor,
                         const double* lambda, double* v) noexcept override {
    std::fill(v, v + dims_.nnz_hess, 0.0);
    // The stages of the last Jacobian, when it was at z (Ipopt's order).
    EvalStatus s = Simulate(z, true);
    if (s != EvalStatus::kOk) return s;
    const double span = Span(z);
    const int nq = integrator_.nq();
    for (int k = 0; k < N_; ++k) {
      for (int i = 0; i < nx_; ++i) weight_(i) = -lambda[k * nx_ + i];
      s = integrator_.Hessian(segments_[k], weight_.data(), obj_factor, &hseg_,
                              &error_);
      if (s != EvalStatus::kOk) return s;
      // The path constraints at knot k: (x_k, u_k) are q's first w entries,
      // t_k's derivatives go to S with the factor tau_k.
      s = AddPathHessian(z, k, lambda, nx_ + 2 * nu_, &hseg_);
      if (s != EvalStatus::kOk) return s;
      const int* pos = &seg_pos_[static_cast<size_t>(k) * nq * nq];
      for (int a = 0; a < nq; ++a) {
        for (int b = 0; b <= a; ++b) {
          if (pos[a * nq + b] >= 0) v[pos[a * nq + b]] += hseg_(a, b);
        }
      }
    }
    // Knot N: (x_N, u_N, t_f), its path constraints and the terminal cost.
    hknot_.setZero();
    s = AddPathHessian(z, N_, lambda, w_, &hknot_);
    if (s != EvalStatus::kOk) return s;
    s = problem_.TerminalHessian(t0_ + span, z + N_ * w_, obj_factor,
                                 th_.data());
    if (s != EvalStatus::kOk) return Fail(s);
    Eigen::Map<const Eigen::MatrixXd> TH(th_.data(), nx_ + 1, nx_ + 1);
    hknot_.topLeftCorner(nx_, nx_) += TH.topLeftCorner(nx_, nx_);
    hknot_.block(w_, 0, 1, nx_) += TH.block(nx_, 0, 1, nx_);
    hknot_.block(0, w_, nx_, 1) += TH.block(0, nx_, nx_, 1);
    hknot_(w_, w_) += TH(nx_, nx_);
    const int nb = w_ + 1;
    for (int a = 0; a < nb; ++a) {
      for (int b = 0; b <= a; ++b) {
        if (knot_pos_[a * nb + b] >= 0)
          v[knot_pos_[a * nb + b]] += hknot_(a, b);
      }
    }
    return EvalStatus::kOk;
  }

  const char* last_error() const noexcept override { return error_.c_str(); }

  EvalStatus ToTrajectory(const double* z,
                          Trajectory* out) const noexcept override {
    try {
      // Each segment from its own start x_k (a fresh integrator: this method
      // is const and must not disturb the evaluation cache).
      return shooting::StepTrajectory(
          problem_, config_, tau_, t0_, Span(z),
          [&](int k, const Eigen::VectorXd&) { return z + k * w_; },
          [&](int k) { return z + k * w_ + nx_; }, out, &error_);
    } catch (const std::exception& e) {
      error_ = e.what();
      return EvalStatus::kFatal;
    }
  }

 private:
  int T() const { return (N_ + 1) * w_; }
  int PathRow(int k) const { return N_ * nx_ + k * nc_; }
  double Span(const double* z) const {
    return free_ ? z[T()] - t0_ : info_.final_time - t0_;
  }
  double KnotTime(const double* z, int k) const {
    return t0_ + tau_[k] * Span(z);
  }
  EvalStatus Fail(EvalStatus s) {
    error_ = problem_.last_error();
    return s;
  }

  // The variable of entry a of segment k's q = (x_k, u_k, u_{k+1}, S), -1
  // for S when t_f is fixed; of entry a of knot N's (x_N, u_N, t).
  int SegmentVar(int k, int a) const {
    if (a < w_) return k * w_ + a;
    if (a < w_ + nu_) return (k + 1) * w_ + nx_ + (a - w_);
    return free_ ? T() : -1;
  }
  int KnotVar(int a) const {
    if (a < w_) return N_ * w_ + a;
    return free_ ? T() : -1;
  }

  // The lower triangle of the union of the blocks; the position of each
  // block entry (a >= b, both variables, ordered like the block since the
  // variables increase with a) in it.
  void BuildHessianStructure() {
    std::map<std::pair<int, int>, int> index;
    auto position = [&](int r, int c) {
      auto [it, inserted] =
          index.emplace(std::make_pair(r, c), static_cast<int>(index.size()));
      if (inserted) {
        hess_rows_.push_back(r);
        hess_cols_.push_back(c);
      }
      return it->second;
    };
    const int nq = nx_ + 2 * nu_ + 1;
    seg_pos_.assign(static_cast<size_t>(N_) * nq * nq, -1);
    for (int k = 0; k < N_; ++k) {
      for (int a = 0; a < nq; ++a) {
        for (int b = 0; b <= a; ++b) {
          const int va = SegmentVar(k, a), vb = SegmentVar(k, b);
          if (va < 0 || vb < 0) continue;
          seg_pos_[static_cast<size_t>(k) * nq * nq + a * nq + b] =
              position(va, vb);
        }
      }
    }
    const int nb = w_ + 1;
    knot_pos_.assign(nb * nb, -1);
    for (int a = 0; a < nb; ++a) {
      for (int b = 0; b <= a; ++b) {
        const int va = KnotVar(a), vb = KnotVar(b);
        if (va < 0 || vb < 0) continue;
        knot_pos_[a * nb + b] = position(va, vb);
      }
    }
    dims_.nnz_hess = static_cast<int>(hess_rows_.size());
  }

  // Adds the Hessian of nu_k^T c(t_k, x_k, u_k) to a block whose first w
  // entries are (x_k, u_k) and whose entry it is the time variable S (t_k =
  // t_0 + tau_k S).
  EvalStatus AddPathHessian(const double* z, int k, const double* lambda,
                            int it, Eigen::MatrixXd* block) {
    if (nc_ == 0) return EvalStatus::kOk;
    EvalStatus s = problem_.PointHessian(KnotTime(z, k), z + k * w_,
                                         z + k * w_ + nx_, zero_mu_.data(), 0.0,
                                         lambda + PathRow(k), ph_.data());
    if (s != EvalStatus::kOk) return Fail(s);
    shooting::ScatterPointHessian(ph_.data(), w_, it, tau_[k], block);
    return EvalStatus::kOk;
  }

  // Integrates every segment at z, once per point (Ipopt asks for f, g and
  // their derivatives at the same point).
  EvalStatus Simulate(const double* z, bool derivatives) {
    const bool same =
        std::memcmp(z, last_z_.data(), sizeof(double) * dims_.n) == 0;
    if (same && (have_derivatives_ || !derivatives)) return EvalStatus::kOk;
    const double span = Span(z);
    for (int k = 0; k < N_; ++k) {
      EvalStatus s = integrator_.Integrate(
          t0_, span, tau_[k], tau_[k + 1], z + k * w_, z + k * w_ + nx_,
          z + (k + 1) * w_ + nx_, derivatives, &segments_[k], &error_);
      if (s != EvalStatus::kOk) {
        std::fill(last_z_.begin(), last_z_.end(), NAN);
        return s;
      }
    }
    std::copy(z, z + dims_.n, last_z_.begin());
    have_derivatives_ = derivatives;
    return EvalStatus::kOk;
  }

  const Problem& problem_;
  const ProblemInfo& info_;
  ShootingConfig config_;
  std::vector<double> tau_;
  SegmentIntegrator integrator_;
  int nx_, nu_, nc_, w_, N_;
  bool free_;
  double t0_;
  NlpDims dims_;
  std::vector<double> z0_, c_, cjac_, tg_, last_z_;
  bool have_derivatives_ = false;
  std::vector<SegmentOutput> segments_;
  SegmentOutput dynamics_segment_;  // EvalDynamics's.
  // Hessian: structure, block positions, workspace.
  std::vector<int> hess_rows_, hess_cols_, seg_pos_, knot_pos_;
  Eigen::MatrixXd hseg_, hknot_;
  Eigen::VectorXd weight_;
  std::vector<double> ph_, th_, zero_mu_;
  mutable std::string error_;
};

class MultipleShooting final : public TranscriptionBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "multiple-shooting";
    m.version = "1.0";
    m.description =
        "multiple shooting: segment start states and knot controls (linear), "
        "continuity constraints; Euler, RK4, backward Euler, implicit midpoint";
    m.capabilities = kSupportsPathConstraints | kSupportsBounds |
                     kSupportsFreeFinalTime | kProvidesHessian;
    m.options = shooting::ShootingOptions();
    return m;
  }
  explicit MultipleShooting(const Options& o) : config_(o) {}

 protected:
  std::unique_ptr<TranscribedNlp> DoTranscribe(
      const Problem& problem, const Grid& grid,
      const Trajectory& guess) override {
    // Stage k: (x_k, u_k); continuity row block k goes to stage k, and its
    // rows x_{k+1} - Phi_k(x_k, u_k, u_{k+1}, S) are explicit dynamics.
    const ProblemInfo& info = problem.info();
    const int N = grid.intervals(), nx = info.nx();
    std::vector<int> dynamics_rows(N);
    for (int k = 0; k < N; ++k) dynamics_rows[k] = k * nx;
    return WithStages(
        std::make_unique<MultipleShootingNlp>(problem, grid, guess, config_),
        PointMajorStages(N + 1, nx + info.nu(), 1,
                         info.free_final_time ? 1 : 0),
        nx, dynamics_rows);
  }

 private:
  ShootingConfig config_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::MultipleShooting);
