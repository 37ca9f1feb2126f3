// Points, quadrature weights and differentiation matrices of orthogonal
// collocation on the reference interval [-1, 1]: Legendre-Gauss (LG),
// Legendre-Gauss-Radau (LGR, with the left end -1) and Legendre-Gauss-
// Lobatto (LGL), computed by Newton's method on the Legendre polynomials
// (Canuto, Hussaini, Quarteroni and Zang 2006, section 2.3; Garg et al.
// 2010 for the three schemes side by side).
//
// Conventions. For a scheme of degree p the state polynomial has degree p
// and is the Lagrange interpolant through p + 1 support points:
//   LGR: the p Radau points (collocated) and +1 (not collocated);
//   LGL: the p + 1 Lobatto points, every one collocated;
//   LG:  -1 (not collocated) and the p Gauss points (collocated); the state
//        at +1 follows from the Gauss quadrature of the dynamics.
// `support` lists the support points in increasing order; `collocated`
// their indices that carry a defect, in order; `weights` the quadrature
// weights at the collocated points (exact for polynomials of degree 2p - 1
// (LG), 2p - 2 (LGR), 2p - 3 (LGL, p + 1 points)); `diff` the derivative of
// the interpolant at each collocated point as a row over the support
// points: diff[i * support.size() + j] = l_j'(support[collocated[i]]).
//
// Thread safety: pure functions.
#ifndef TRAJBENCH_PLUGINS_TRANSCRIPTIONS_COMMON_ORTHOGONAL_POINTS_H_
#define TRAJBENCH_PLUGINS_TRANSCRIPTIONS_COMMON_ORTHOGONAL_POINTS_H_

#include <string_view>
#include <vector>

namespace trajbench::collocation {

enum class Scheme { kGauss, kRadau, kLobatto };

// "gauss", "radau" or "lobatto".
std::string_view SchemeName(Scheme s);

struct OrthogonalPoints {
  Scheme scheme = Scheme::kRadau;
  int degree = 0;
  std::vector<double> support;  // Increasing, in [-1, 1]; degree + 1 points.
  std::vector<int> collocated;  // Indices into support.
  std::vector<double> weights;  // One per collocated point; sum 2.
  std::vector<double> diff;     // collocated.size() x support.size().
};

// The points of `scheme` for a polynomial of degree `degree` (>= 1; >= 2 for
// LGL, whose degree 1 would collocate both ends of a line). Throws
// std::invalid_argument for a degree out of range (1..60).
OrthogonalPoints MakeOrthogonalPoints(Scheme scheme, int degree);

// The Legendre polynomial P_n(x) and its derivative (three-term
// recurrence).
void Legendre(int n, double x, double* p, double* dp);

}  // namespace trajbench::collocation

#endif  // TRAJBENCH_PLUGINS_TRANSCRIPTIONS_COMMON_ORTHOGONAL_POINTS_H_
