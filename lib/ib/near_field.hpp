// The near-field mobility of the fluid between rod nodes, for the implicit part of the split
// (implicit_split.hpp): what moves the nodes of rods in contact apart besides the slip.
//
// A point force f at x moves the fluid at x + r by M(r) f (spread, solve, interpolate: eq.
// 20-22 without slip). On the grid M depends on where x sits in its cell only weakly, so the
// near field is taken isotropic, measured once (IBCoupling::MeasureNearField) and fitted by
//   M(r) = P(rho^2) I + Q(rho^2) r r^T,   rho = |r|,  P and Q polynomials in (rho / R)^2,
// which is smooth at r = 0. Within the reach R of the kernel the implicit part uses
//   M_nf(r) = (P(rho^2) - P(R^2)) I + (Q(rho^2) - Q(R^2)) r r^T,   0 beyond R,
// which vanishes continuously at R; loads in equal and opposite pairs (the repulsion) do not
// see the shift where both ends of a pair are within R.
// The near-field velocity of forces f_l at the source nodes l is
//   V_k = sum_l M_nf(X_k - X_l) f_l   (every node k, l = k included),
// and its Jacobian d V_k / d X_j = sum_l M_nf(X_k - X_l) d f_l / d X_j
//   + (d M_nf(r) / d r) f_l (delta_kj - delta_lj).
// The translational part only: the fluid's rotation from the forces stays explicit.
#pragma once

#include "ib/repulsion.hpp"

#include <Eigen/Dense>

#include <array>
#include <vector>

namespace flagella {

struct NearFieldMobility {
  double radius = 0;              // R (um); 0: no near field
  std::array<double, 4> P{}, Q{}; // coefficients of 1, s, s^2, s^3 with s = (rho / R)^2
  // M(r) of the fit (without the shift at R), for |r| <= R.
  Eigen::Matrix3d Fitted(const Eigen::Vector3d &r) const;
  // M_nf(r) of the file comment.
  Eigen::Matrix3d Matrix(const Eigen::Vector3d &r) const;
  // sum_c (d M_nf / d r_c) f e_c^T: the derivative of M_nf(r) f with respect to r.
  Eigen::Matrix3d Derivative(const Eigen::Vector3d &r, const Eigen::Vector3d &f) const;
};

// Fits P and Q (cubics in s) by least squares to measured perpendicular and parallel responses
// a(rho_i) (force normal to r) and c(rho_i) (force along r): M = a I + (c - a) r r^T / rho^2.
// Returns the largest deviation of the fit from the measurements, relative to a(0).
double FitNearField(double radius, const std::vector<double> &rho, const std::vector<double> &a,
                    const std::vector<double> &c, NearFieldMobility &m);

// V_k += sum over sources l of M_nf(X_k - X_l) f_l for every node k (sources: indices into X).
void AddNearFieldVelocities(const NearFieldMobility &m, const std::vector<Eigen::Vector3d> &X,
                            const std::vector<int> &sources, const std::vector<Eigen::Vector3d> &f,
                            std::vector<Eigen::Vector3d> &V);

// The blocks d V_k / d X_j of the near-field velocity of forces f whose Jacobian between nodes
// is `dfdx` (d f_k / d X_l for l != k; the self blocks are minus their row sums, as for the
// repulsion). The sources are the nodes that appear in dfdx. One block per (k, j), by k.
void NearFieldJacobian(const NearFieldMobility &m, const std::vector<Eigen::Vector3d> &X,
                       const std::vector<Eigen::Vector3d> &f,
                       const std::vector<CrossRodBlock> &dfdx, std::vector<CrossRodBlock> &blocks);

} // namespace flagella
