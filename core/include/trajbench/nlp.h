// The NLP contract, shaped like Ipopt's TNLP so that a
// solver plugin is a thin adapter:
//
//   min_z f(z)  s.t.  z_l <= z <= z_u,  g_l <= g(z) <= g_u,
//
// with n variables and m constraints. The Jacobian of g and the Hessian of
// the Lagrangian  L = obj_factor * f(z) + lambda^T g(z)  are sparse triplets
// (row, column, value), 0-based. Their structure is fixed when the NLP is
// built; evaluations only write values, in the order of the structure.
// Duplicate (row, column) entries are summed. The Hessian gives only the
// lower triangle (row >= column). Infinite bounds are +-kInfinity.
//
// Every method is noexcept and crosses the plugin boundary with plain data:
// an evaluation returns EvalStatus, and after a failed one last_error()
// explains it. Evaluations allocate nothing (every buffer lives in the NLP,
// allocated when it is built), so an Nlp is not thread-safe: one solver
// thread at a time.
#ifndef TRAJBENCH_NLP_H_
#define TRAJBENCH_NLP_H_

#include <exception>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajbench/status.h"
#include "trajbench/trajectory.h"

namespace trajbench {

// Multipliers at a point, in Ipopt's sign convention (kkt.h). Empty vectors
// mean there are none; otherwise constraints has m entries and lower, upper
// n.
struct Multipliers {
  std::vector<double> constraints;  // lambda.
  std::vector<double> lower;        // z_lower >= 0.
  std::vector<double> upper;        // z_upper >= 0.
  bool empty() const { return constraints.empty() && lower.empty(); }
};

struct NlpDims {
  int n = 0;         // Variables.
  int m = 0;         // Constraints.
  int nnz_jac = 0;   // Entries of the constraint Jacobian's structure.
  int nnz_hess = 0;  // Entries of the Lagrangian Hessian's lower triangle.
};

// The stage structure of an NLP, for solvers that exploit it
// (a Riccati recursion or a block-tridiagonal factorization of the KKT
// system). Stages k = 0 .. S-1 (S = num_stages()), in order of time:
//   - stage k owns the variables [var_begin[k], var_begin[k+1]) and the
//     constraint rows [row_begin[k], row_begin[k+1]); var_begin[0] = 0 and
//     row_begin[0] = 0, both nondecreasing, row_begin[S] = m;
//   - the variables [var_begin[S], n) are global (a free final time): any
//     row may touch them;
//   - a row of stage k touches only variables of stages k and k+1 and the
//     global ones, and the Lagrangian's Hessian couples only variables of
//     the same or adjacent stages, or a global one.
// Explicit dynamics (optional; num_states = 0 if none), for solvers that
// roll the dynamics forward (DDP): each stage k >= 1 begins with
// num_states state variables x_k, and stage k < S-1 has among its rows the
// num_states rows dynamics_row[k], dynamics_row[k] + 1, ... of the form
//   x_{k+1,i} - F_{k,i}(w_k) = 0,   i = 0 .. num_states-1,
// where w_k is stage k's variables, stage k+1's variables after its state,
// and the global ones: the rows are linear in x_{k+1} with the identity as
// its Jacobian, and Nlp::EvalDynamics evaluates F_k alone.
// CheckStageView (stage_view.h) checks all of it against the structures.
struct StageView {
  std::vector<int> var_begin;  // S + 1 entries.
  std::vector<int> row_begin;  // S + 1 entries.
  int num_states = 0;
  std::vector<int> dynamics_row;  // S - 1 entries if num_states > 0.
  int num_stages() const { return static_cast<int>(var_begin.size()) - 1; }
  bool has_dynamics() const { return num_states > 0; }
};

class Nlp {
 public:
  virtual ~Nlp() = default;

  virtual NlpDims dims() const noexcept = 0;
  // Arrays of size n (z_l, z_u) and m (g_l, g_u).
  virtual void Bounds(double* z_l, double* z_u, double* g_l,
                      double* g_u) const noexcept = 0;
  virtual void InitialPoint(double* z) const noexcept = 0;
  // Arrays of size nnz_jac.
  virtual void JacobianStructure(int* rows, int* cols) const noexcept = 0;
  // False if the NLP provides no Hessian (the solver must approximate).
  virtual bool has_hessian() const noexcept = 0;
  // Arrays of size nnz_hess; lower triangle.
  virtual void HessianStructure(int* rows, int* cols) const noexcept = 0;

  virtual EvalStatus EvalF(const double* z, double* f) noexcept = 0;
  virtual EvalStatus EvalGradF(const double* z, double* grad) noexcept = 0;
  virtual EvalStatus EvalG(const double* z, double* g) noexcept = 0;
  virtual EvalStatus EvalJacobian(const double* z, double* values) noexcept = 0;
  // lambda has m entries.
  virtual EvalStatus EvalHessian(const double* z, double obj_factor,
                                 const double* lambda,
                                 double* values) noexcept = 0;

  // Explanation of the last evaluation that did not return kOk. Owned by the
  // NLP, valid until its next evaluation.
  virtual const char* last_error() const noexcept = 0;

  // Fills `view` and returns true if the NLP has a stage structure
  // (StageView); false if it has none (single shooting, whose rows all
  // depend on every control; any NLP not made by a transcription). A
  // transcription's NLP reaches the solver behind the host's wrapper,
  // which forwards this. WithStages (stage_view.h) gives one to an NLP
  // whose variables are in stage order.
  virtual bool Stages(StageView* view) const noexcept {
    (void)view;
    return false;
  }

  // Fills `m` (m and n entries, kkt.h's convention) and returns true if the
  // NLP has multipliers to start from with its initial point: a
  // transcription's NLP built from a guess that carries Duals (a
  // refinement's later pass). False if it has none. Forwarded like Stages.
  virtual bool InitialMultipliers(Multipliers* m) const noexcept {
    (void)m;
    return false;
  }

  // For an NLP whose stage view has explicit dynamics: writes F_k(w_k) at z
  // (StageView; num_states entries into x_next), 0 <= k < S-1, evaluating
  // stage k's dynamics alone, so that a rollout over the stages costs one
  // EvalG. It reads only w_k's entries of z. kFatal for an NLP without
  // explicit dynamics. Forwarded like Stages.
  virtual EvalStatus EvalDynamics(int k, const double* z,
                                  double* x_next) noexcept {
    (void)k, (void)z, (void)x_next;
    return EvalStatus::kFatal;
  }
};

// An NLP made by a transcription: it can also turn a point back into the
// continuous trajectory its discretization implies.
class TranscribedNlp : public Nlp {
 public:
  // Fills `out` from the point z (n entries). EvalError if the dynamics
  // cannot be evaluated there.
  virtual EvalStatus ToTrajectory(const double* z,
                                  Trajectory* out) const noexcept = 0;

  // Fills `out` with the multipliers `m` at the point z as functions of
  // time (Duals, trajectory.h) and returns true, if the transcription maps
  // them; an NLP of the same transcription on another grid, built from a
  // guess carrying them, then starts from them (InitialMultipliers). False
  // if it has no such map.
  virtual bool ToDuals(const double* z, const Multipliers& m,
                       Duals* out) const noexcept {
    (void)z, (void)m, (void)out;
    return false;
  }
};

// Throw this from an evaluation hook of an SDK base class for a point where
// the function is undefined; it becomes EvalStatus::kEvalError. Any other
// exception becomes kFatal.
class EvalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace internal {
// Runs `body` (returning EvalStatus), turning exceptions into statuses and
// messages. The SDK's boundary glue; never lets an exception escape.
template <class Body>
EvalStatus GuardEval(std::string* error, Body&& body) noexcept {
  try {
    return body();
  } catch (const EvalError& e) {
    *error = e.what();
    return EvalStatus::kEvalError;
  } catch (const std::exception& e) {
    *error = e.what();
    return EvalStatus::kFatal;
  } catch (...) {
    *error = "unknown exception";
    return EvalStatus::kFatal;
  }
}
}  // namespace internal

}  // namespace trajbench

#endif  // TRAJBENCH_NLP_H_
