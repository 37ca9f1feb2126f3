// Lagrange interpolation in barycentric form (Berrut and Trefethen 2004):
// the interpolant of orthogonal collocation, its differentiation matrices,
// and the piecewise-polynomial trajectories that carry it.
//
// Nodes are distinct doubles, best mapped to [-1, 1] first: the weights
// grow as 2^n / n there and overflow for thousands of nodes on a short
// interval in seconds. Thread safety: pure functions.
#ifndef TRAJBENCH_LAGRANGE_H_
#define TRAJBENCH_LAGRANGE_H_

#include <vector>

namespace trajbench {

// w[j] = 1 / prod_{k != j} (x_j - x_k) (Berrut and Trefethen, eq. 3.2),
// for the n nodes x; n >= 1, w has n entries.
void BarycentricWeights(const double* x, int n, double* w);

// The Lagrange basis of the nodes x (weights w from BarycentricWeights) at
// y: l[j] = l_j(y) and, if dl is not null, dl[j] = l_j'(y); n entries each.
// Exact at a node (l = the unit vector there). O(n^2).
void LagrangeBasis(const double* x, const double* w, int n, double y, double* l,
                   double* dl);

// The differentiation matrix of the nodes: d[i * n + j] = l_j'(x_i)
// (Berrut and Trefethen, eq. 9.4, with the diagonal from the row sums).
std::vector<double> DifferentiationMatrix(const std::vector<double>& x);

}  // namespace trajbench

#endif  // TRAJBENCH_LAGRANGE_H_
