// The KKT system of an interior-point step, factorized through the NLP's
// stage view (trajbench/nlp.h, StageView):
//
//   K = [ W + D_w    J^T  ]     W: the Lagrangian's Hessian (n x n),
//       [ J       -D_c   ],     J: the constraint Jacobian (m x n),
//
// D_w (n entries) and D_c (m entries) diagonal: the barrier terms and the
// regularizations of inertia correction. Ordered stage by stage, each
// stage's variables then its rows, K is block tridiagonal with a border
// (the global variables, a free final time); it is factorized as
// K = L diag(S_0, ..., S_{N-1}, S_G) L^T by block elimination over the
// stages, S_k = K_kk - C_k S_{k-1}^{-1} C_k^T with C_k the coupling of
// stage k to stage k - 1, the border by its Schur complement S_G, each
// dense S by Bunch and Kaufman's symmetric indefinite LDL^T (DenseLdlt).
// Its inertia is the sum of the blocks' (Sylvester's law of inertia), which
// the interior point needs: n positive and m negative eigenvalues.
// Cost O(N s^3) for stages of s variables and rows, where a sparse LDL^T of
// K knows nothing of the stages.
//
// Not thread-safe; the factorization allocates only when constructed.
#ifndef TRAJBENCH_PLUGINS_SOLVERS_COMMON_BLOCK_KKT_H_
#define TRAJBENCH_PLUGINS_SOLVERS_COMMON_BLOCK_KKT_H_

#include <Eigen/Dense>
#include <vector>

#include "trajbench/nlp.h"

namespace trajbench::solvers {

struct Inertia {
  int positive = 0, negative = 0, zero = 0;
};

// P A P^T = L D L^T of a dense symmetric matrix, D block diagonal with 1 x 1
// and 2 x 2 blocks, by Bunch and Kaufman's partial pivoting (Bunch and
// Kaufman 1977; Golub and Van Loan, Matrix Computations, 4th ed., sec.
// 4.4.4; LAPACK's dsytf2), alpha = (1 + sqrt(17)) / 8.
class DenseLdlt {
 public:
  // Room for matrices up to `capacity` rows.
  explicit DenseLdlt(int capacity = 0);
  // Factorizes the symmetric `a` (only its lower triangle is read). A pivot
  // of magnitude at most zero_tolerance times its row's largest entry in
  // `a` counts as zero.
  void Factorize(const Eigen::Ref<const Eigen::MatrixXd>& a,
                 double zero_tolerance = 1e-20);
  const Inertia& inertia() const { return inertia_; }
  // x = A^{-1} b, in place; b has size() rows, any number of columns.
  // Precondition: no zero pivot.
  void Solve(Eigen::Ref<Eigen::MatrixXd> b) const;
  int size() const { return n_; }

 private:
  int n_ = 0;
  Eigen::MatrixXd work_, l_;
  Eigen::VectorXd diag_, offdiag_;  // D: diagonal, and the 2 x 2 blocks'.
  Eigen::VectorXd scale_;           // Per row of P A, its largest |entry|.
  // P as the interchanges of the elimination, in order: row i with row
  // swap_[i] (LAPACK's ipiv).
  std::vector<int> swap_;
  std::vector<int> step_;  // 1 or 2 at the first row of each block, else 0.
  Inertia inertia_;
};

class BlockKkt {
 public:
  // The structure: the stage view and the sparsity of J and W (lower
  // triangle), as the NLP gives them. Throws std::invalid_argument if an
  // entry couples stages that are not adjacent (a view CheckStageView
  // would reject).
  BlockKkt(const StageView& view, const NlpDims& dims, const int* jac_rows,
           const int* jac_cols, const int* hess_rows, const int* hess_cols);

  // Assembles K from the values of J and W (in the order of the structure)
  // and the diagonals, and factorizes it.
  void Factorize(const double* jac_values, const double* hess_values,
                 const double* d_w, const double* d_c);
  // The inertia of the last factorization.
  Inertia inertia() const;
  // Solves K x = r in place: r holds (x part, n entries; row part, m).
  // The elimination does not pivot across stages, so a stage whose rows
  // nearly depend on each other within its own variables loses digits (to
  // 1e-7 relative on goddard-rocket's Hermite-Simpson KKT); iterative
  // refinement on the residual of K (at most max_refinement steps, until
  // the backward error ||r - K x|| / (||K|| ||x|| + ||r||), inf-norms, is
  // at most 1e-15) recovers them, as Ipopt refines its own solves.
  // Returns that backward error.
  // Precondition: the last factorization found no zero pivot.
  double Solve(double* r, int max_refinement = 5) const;

  int num_stages() const { return static_cast<int>(size_.size()); }

 private:
  struct Place {
    int block;  // Stage, or num_stages() for the border.
    int offset;
  };
  Place VarPlace(int j) const { return var_place_[j]; }
  Place RowPlace(int r) const { return row_place_[r]; }
  // Adds v at (a, b) of K, and at (b, a) where that is stored.
  void Add(Place a, Place b, double v);
  // x = K~^{-1} r by the factors, in place.
  void SolveOnce(double* r) const;
  // out = K x, from the values of the last Factorize.
  void Multiply(const double* x, double* out) const;

  int n_ = 0, m_ = 0, border_ = 0;
  std::vector<int> size_;  // Per stage: its variables and rows.
  std::vector<Place> var_place_, row_place_;
  std::vector<int> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
  // The last Factorize's values, for the residuals of refinement.
  std::vector<double> jac_, hess_, d_w_, d_c_;
  double norm_ = 0;  // ||K||_inf.
  mutable std::vector<double> rhs_, x_, residual_;
  // Per stage k: K_kk, the coupling C_k = K_{k,k-1} (empty for k = 0), the
  // border's block K_{G,k}, and, after factorizing, S_k's factors.
  std::vector<Eigen::MatrixXd> diag_, coupling_, border_block_;
  Eigen::MatrixXd border_diag_;
  std::vector<DenseLdlt> factor_;
  DenseLdlt border_factor_;
  // Workspace of the elimination.
  std::vector<Eigen::MatrixXd> solved_coupling_;  // S_{k-1}^{-1} C_k^T.
  std::vector<Eigen::MatrixXd> solved_border_;    // S_k^{-1} B_k^T.
  mutable std::vector<Eigen::VectorXd> y_;
  mutable Eigen::VectorXd y_border_;
};

}  // namespace trajbench::solvers

#endif  // TRAJBENCH_PLUGINS_SOLVERS_COMMON_BLOCK_KKT_H_
