// The regularized delta function of the generalized IB method (Lim & Peskin 2012, eq. 24-26).
//
//   delta_c(x) = phi(x_1/c) phi(x_2/c) phi(x_3/c) / c^3,   c = m h, m a positive integer,
//   phi(r) = (3 - 2|r| + sqrt(1 + 4|r| - 4r^2)) / 8        for |r| <= 1,
//            (5 - 2|r| - sqrt(-7 + 12|r| - 4r^2)) / 8      for 1 <= |r| <= 2, 0 beyond.
// For integer lattices: sum_j phi(r - j) = 1, sum_j (r - j) phi(r - j) = 0,
// sum_j phi(r - j)^2 = 3/8 for every r. With c = m h the grid samples phi at spacing 1/m,
// i.e. m interleaved integer lattices, so the weights below carry a factor 1/m.
#pragma once

#include <cmath>

namespace flagella {

inline double Phi(double r) {
  const double a = std::abs(r);
  if (a <= 1) return (3 - 2 * a + std::sqrt(1 + 4 * a - 4 * a * a)) / 8;
  if (a < 2) return (5 - 2 * a - std::sqrt(std::fmax(0.0, -7 + 12 * a - 4 * a * a))) / 8;
  return 0;
}

// One-dimensional weights of a point at grid coordinate xi (position / h, already shifted
// so that grid point j sits at xi = j) for kernel width m: the 4m points j = first, ...,
// first + 4m - 1 get weight[l] = phi((first + l - xi)/m)/m, which sum to 1.
inline int KernelWeights(double xi, int m, double *weight) {
  const int first = static_cast<int>(std::floor(xi - 2 * m)) + 1;
  for (int l = 0; l < 4 * m; ++l) weight[l] = Phi((first + l - xi) / m) / m;
  return first;
}

} // namespace flagella
