#include "trajbench/stage_view.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <utility>

namespace trajbench {
namespace {

// The NLP with its constraint rows permuted: row r of the inner NLP is row
// row_of_[r] of this one. Variables are unchanged.
class StagedNlp final : public TranscribedNlp {
 public:
  StagedNlp(std::unique_ptr<TranscribedNlp> inner, std::vector<int> row_of,
            StageView view)
      : inner_(std::move(inner)),
        row_of_(std::move(row_of)),
        view_(std::move(view)),
        g_(std::max<size_t>(1, row_of_.size())),
        lambda_(std::max<size_t>(1, row_of_.size())) {}

  NlpDims dims() const noexcept override { return inner_->dims(); }
  void Bounds(double* zl, double* zu, double* gl,
              double* gu) const noexcept override {
    inner_->Bounds(zl, zu, g_.data(), lambda_.data());
    for (size_t r = 0; r < row_of_.size(); ++r) {
      gl[row_of_[r]] = g_[r];
      gu[row_of_[r]] = lambda_[r];
    }
  }
  void InitialPoint(double* z) const noexcept override {
    inner_->InitialPoint(z);
  }
  void JacobianStructure(int* rows, int* cols) const noexcept override {
    inner_->JacobianStructure(rows, cols);
    const int nnz = inner_->dims().nnz_jac;
    for (int e = 0; e < nnz; ++e) rows[e] = row_of_[rows[e]];
  }
  bool has_hessian() const noexcept override { return inner_->has_hessian(); }
  void HessianStructure(int* rows, int* cols) const noexcept override {
    inner_->HessianStructure(rows, cols);
  }
  EvalStatus EvalF(const double* z, double* f) noexcept override {
    return inner_->EvalF(z, f);
  }
  EvalStatus EvalGradF(const double* z, double* grad) noexcept override {
    return inner_->EvalGradF(z, grad);
  }
  EvalStatus EvalG(const double* z, double* g) noexcept override {
    const EvalStatus s = inner_->EvalG(z, g_.data());
    for (size_t r = 0; r < row_of_.size(); ++r) g[row_of_[r]] = g_[r];
    return s;
  }
  EvalStatus EvalJacobian(const double* z, double* values) noexcept override {
    return inner_->EvalJacobian(z, values);  // Entries keep their order.
  }
  EvalStatus EvalHessian(const double* z, double obj_factor,
                         const double* lambda,
                         double* values) noexcept override {
    for (size_t r = 0; r < row_of_.size(); ++r) lambda_[r] = lambda[row_of_[r]];
    return inner_->EvalHessian(z, obj_factor, lambda_.data(), values);
  }
  const char* last_error() const noexcept override {
    return inner_->last_error();
  }
  EvalStatus ToTrajectory(const double* z,
                          Trajectory* out) const noexcept override {
    return inner_->ToTrajectory(z, out);
  }
  bool Stages(StageView* view) const noexcept override {
    *view = view_;
    return true;
  }
  EvalStatus EvalDynamics(int k, const double* z,
                          double* x_next) noexcept override {
    return inner_->EvalDynamics(k, z, x_next);
  }
  // Multipliers cross the wrapper in its row order, and in the inner NLP's
  // inside it.
  bool InitialMultipliers(Multipliers* m) const noexcept override {
    if (!inner_->InitialMultipliers(m)) return false;
    if (m->constraints.size() != row_of_.size()) return false;
    std::vector<double> inner = std::move(m->constraints);
    m->constraints.resize(row_of_.size());
    for (size_t r = 0; r < row_of_.size(); ++r) {
      m->constraints[row_of_[r]] = inner[r];
    }
    return true;
  }
  bool ToDuals(const double* z, const Multipliers& m,
               Duals* out) const noexcept override {
    if (m.constraints.size() != row_of_.size()) return false;
    try {
      Multipliers inner = m;
      for (size_t r = 0; r < row_of_.size(); ++r) {
        inner.constraints[r] = m.constraints[row_of_[r]];
      }
      return inner_->ToDuals(z, inner, out);
    } catch (const std::bad_alloc&) {
      return false;
    }
  }

 private:
  std::unique_ptr<TranscribedNlp> inner_;
  std::vector<int> row_of_;
  StageView view_;
  // The inner NLP's constraint values and multipliers (Bounds: its lower
  // and upper bounds), in its row order.
  mutable std::vector<double> g_, lambda_;
};

std::vector<int> StageOf(const std::vector<int>& begin, int size) {
  std::vector<int> stage(size, -1);
  for (size_t k = 0; k + 1 < begin.size(); ++k) {
    for (int j = begin[k]; j < begin[k + 1] && j < size; ++j) {
      stage[j] = static_cast<int>(k);
    }
  }
  return stage;
}

}  // namespace

std::string CheckStageView(const StageView& view, const NlpDims& dims,
                           const int* jac_rows, const int* jac_cols,
                           const int* hess_rows, const int* hess_cols) {
  const int S = view.num_stages();
  if (S < 1 || view.row_begin.size() != view.var_begin.size()) {
    return "the view needs S + 1 >= 2 variable and row boundaries, as many "
           "of each (has " +
           std::to_string(view.var_begin.size()) + " and " +
           std::to_string(view.row_begin.size()) + ")";
  }
  if (view.var_begin[0] != 0 || view.row_begin[0] != 0) {
    return "the first stage must begin at variable 0 and row 0";
  }
  for (int k = 0; k < S; ++k) {
    if (view.var_begin[k + 1] < view.var_begin[k] ||
        view.row_begin[k + 1] < view.row_begin[k]) {
      return "stage " + std::to_string(k) + " ends before it begins";
    }
  }
  if (view.row_begin[S] != dims.m) {
    return "the stages' rows end at " + std::to_string(view.row_begin[S]) +
           ", not at m = " + std::to_string(dims.m);
  }
  if (view.var_begin[S] > dims.n) {
    return "the stages' variables end at " + std::to_string(view.var_begin[S]) +
           ", beyond n = " + std::to_string(dims.n);
  }
  const std::vector<int> var = StageOf(view.var_begin, dims.n);
  const std::vector<int> row = StageOf(view.row_begin, dims.m);
  for (int e = 0; e < dims.nnz_jac; ++e) {
    const int r = jac_rows[e], c = jac_cols[e];
    if (r < 0 || r >= dims.m || c < 0 || c >= dims.n) {
      return "Jacobian entry " + std::to_string(e) + " is out of range";
    }
    if (var[c] < 0) continue;  // Global.
    if (var[c] != row[r] && var[c] != row[r] + 1) {
      return "Jacobian entry (" + std::to_string(r) + ", " + std::to_string(c) +
             "): row " + std::to_string(r) + " of stage " +
             std::to_string(row[r]) + " touches variable " + std::to_string(c) +
             " of stage " + std::to_string(var[c]);
    }
  }
  if (view.num_states < 0) return "num_states is negative";
  if (view.num_states > 0) {
    const int nx = view.num_states;
    if (static_cast<int>(view.dynamics_row.size()) != S - 1) {
      return "explicit dynamics need S - 1 = " + std::to_string(S - 1) +
             " dynamics_row entries (has " +
             std::to_string(view.dynamics_row.size()) + ")";
    }
    std::vector<int> block(dims.m, -1);  // Row -> its state index i.
    for (int k = 0; k + 1 < S; ++k) {
      const int r0 = view.dynamics_row[k];
      if (view.var_begin[k + 2] - view.var_begin[k + 1] < nx) {
        return "stage " + std::to_string(k + 1) + " has fewer than " +
               std::to_string(nx) + " variables for its state";
      }
      if (r0 < view.row_begin[k] || r0 + nx > view.row_begin[k + 1]) {
        return "the dynamics rows of stage " + std::to_string(k) +
               " are not within its rows";
      }
      for (int i = 0; i < nx; ++i) block[r0 + i] = i;
    }
    std::vector<int> identity(dims.m, 0);
    for (int e = 0; e < dims.nnz_jac; ++e) {
      const int r = jac_rows[e], c = jac_cols[e];
      if (block[r] < 0 || var[c] != row[r] + 1) continue;
      const int state = c - view.var_begin[var[c]];
      if (state >= nx) continue;
      if (state != block[r]) {
        return "dynamics row " + std::to_string(r) + " of stage " +
               std::to_string(row[r]) + " touches state variable " +
               std::to_string(c) + " of stage " + std::to_string(var[c]) +
               " other than its own";
      }
      ++identity[r];
    }
    for (int r = 0; r < dims.m; ++r) {
      if (block[r] >= 0 && identity[r] != 1) {
        return "dynamics row " + std::to_string(r) +
               " has no single entry for its state variable (has " +
               std::to_string(identity[r]) + ")";
      }
    }
  }
  if (hess_rows != nullptr && hess_cols != nullptr) {
    for (int e = 0; e < dims.nnz_hess; ++e) {
      const int i = hess_rows[e], j = hess_cols[e];
      if (i < 0 || i >= dims.n || j < 0 || j >= dims.n) {
        return "Hessian entry " + std::to_string(e) + " is out of range";
      }
      if (var[i] < 0 || var[j] < 0) continue;
      if (std::abs(var[i] - var[j]) > 1) {
        return "Hessian entry (" + std::to_string(i) + ", " +
               std::to_string(j) + ") couples stages " +
               std::to_string(var[i]) + " and " + std::to_string(var[j]);
      }
    }
  }
  return "";
}

std::unique_ptr<TranscribedNlp> WithStages(
    std::unique_ptr<TranscribedNlp> nlp, const std::vector<int>& var_stage,
    int num_states, const std::vector<int>& dynamics_rows) {
  const NlpDims d = nlp->dims();
  if (static_cast<int>(var_stage.size()) != d.n) {
    throw std::invalid_argument(
        "WithStages: " + std::to_string(var_stage.size()) +
        " variable stages for " + std::to_string(d.n) + " variables");
  }
  StageView view;
  view.var_begin = {0};
  int stage = 0;
  bool global = false;
  for (int j = 0; j < d.n; ++j) {
    const int s = var_stage[j];
    const std::string where = "WithStages: variable " + std::to_string(j);
    if (s < 0) {
      global = true;
      continue;
    }
    if (global) {
      throw std::invalid_argument(where +
                                  " has a stage after a global variable");
    }
    if (s != stage && s != stage + 1) {
      throw std::invalid_argument(where + " is in stage " + std::to_string(s) +
                                  " after stage " + std::to_string(stage));
    }
    if (s == stage + 1) view.var_begin.push_back(j);
    stage = s;
  }
  if (d.n > 0 && var_stage[0] > 0) {
    throw std::invalid_argument("WithStages: variable 0 is not in stage 0");
  }
  int staged = 0;
  while (staged < d.n && var_stage[staged] >= 0) ++staged;
  view.var_begin.push_back(staged);
  const int S = view.num_stages();

  // Each row in the lowest stage it touches.
  std::vector<int> rows(d.nnz_jac), cols(d.nnz_jac);
  nlp->JacobianStructure(rows.data(), cols.data());
  std::vector<int> row_stage(d.m, S);  // S: touches no staged variable.
  for (int e = 0; e < d.nnz_jac; ++e) {
    const int s = var_stage[cols[e]];
    if (s >= 0) row_stage[rows[e]] = std::min(row_stage[rows[e]], s);
  }
  for (int& s : row_stage) s = std::min(s, S - 1);
  // Stable counting sort of the rows by stage.
  std::vector<int> count(S + 1, 0);
  for (int s : row_stage) ++count[s + 1];
  view.row_begin.assign(S + 1, 0);
  for (int k = 0; k < S; ++k)
    view.row_begin[k + 1] = view.row_begin[k] + count[k + 1];
  std::vector<int> next(view.row_begin.begin(), view.row_begin.end() - 1);
  std::vector<int> row_of(d.m);
  for (int r = 0; r < d.m; ++r) row_of[r] = next[row_stage[r]]++;
  if (num_states > 0) {
    if (static_cast<int>(dynamics_rows.size()) != S - 1) {
      throw std::invalid_argument(
          "WithStages: " + std::to_string(dynamics_rows.size()) +
          " dynamics blocks for " + std::to_string(S) + " stages");
    }
    view.num_states = num_states;
    for (int k = 0; k + 1 < S; ++k) {
      const int r0 = dynamics_rows[k];
      for (int i = 0; i < num_states; ++i) {
        if (r0 + i >= d.m || row_stage[r0 + i] != k ||
            row_of[r0 + i] != row_of[r0] + i) {
          throw std::invalid_argument(
              "WithStages: dynamics row " + std::to_string(r0 + i) +
              " is not the " + std::to_string(i) + "th of stage " +
              std::to_string(k) + "'s contiguous block");
        }
      }
      view.dynamics_row.push_back(row_of[r0]);
    }
  }
  return std::make_unique<StagedNlp>(std::move(nlp), std::move(row_of),
                                     std::move(view));
}

std::vector<int> PointMajorStages(int points, int width, int points_per_stage,
                                  int globals) {
  std::vector<int> stages;
  stages.reserve(static_cast<size_t>(points) * width + globals);
  for (int p = 0; p < points; ++p) {
    stages.insert(stages.end(), width, p / points_per_stage);
  }
  stages.insert(stages.end(), globals, -1);
  return stages;
}

}  // namespace trajbench
