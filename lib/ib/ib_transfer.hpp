// Spreading and interpolation between Lagrangian rod nodes and the MAC grid
// (Lim & Peskin 2012, eq. 20-22; DESIGN.md section 5).
//
//   spread:      f^b(face) = sum_k f_k delta_c(x_face - X_k) + 1/2 C_ef [sum_k n_k delta_c(x_edge -
//   X_k)] interpolate: U_k = sum_faces u delta_c(x_face - X_k) h^3,
//                W_k = 1/2 sum_edges (C_fe u) delta_c(x_edge - X_k) h^3.
// Each force component goes to the faces of that component, each torque component to the
// edges of that component. These are adjoint: sum_k f_k.U_k + n_k.W_k = sum_faces f^b.u h^3.
//
// Both touch only the kernel supports of the nodes (plus one write of the whole field, the
// uniform value Spread starts from): the curls are applied to the kernel itself, i.e. the
// torque is spread to the faces with the kernel differenced along one direction, and W is
// interpolated from the faces with the same differenced weights, which is C_ef applied to the
// spread edge field and its adjoint C_fe = C_ef^T exactly (up to the order of the sums).
//
// Parallel scheme: every rank holds all nodes. A rank spreads into, and interpolates from,
// only the grid points it owns (kernel indices wrap periodically, positions do not), and the
// interpolated values are summed over ranks, so results do not depend on the rank count
// beyond the order of floating-point sums.
#pragma once

#include "grid/grid.hpp"

#include <Eigen/Dense>

#include <vector>

namespace flagella {

using Vec3 = Eigen::Vector3d;

// Adds sum_k value_k delta_c(x - X_k) to the staggered field `field` (faces or edges).
PetscErrorCode SpreadPoints(const Grid &grid, int m, Staggering where, const std::vector<Vec3> &X,
                            const std::vector<Vec3> &value, Vec field);
// out_k = sum over points of field * delta_c(x - X_k) h^3, summed over all ranks.
PetscErrorCode InterpolatePoints(const Grid &grid, int m, Staggering where, Vec field,
                                 const std::vector<Vec3> &X, std::vector<Vec3> &out);

// The full transfer of the generalized IB method on faces, with scratch edge fields.
class IBTransfer {
public:
  PetscErrorCode Setup(const Grid &grid, int kernel_width);
  PetscErrorCode Destroy();
  // fb <- sum_k f_k delta + 1/2 C_ef sum_k n_k delta (fb is overwritten).
  PetscErrorCode Spread(const std::vector<Vec3> &X, const std::vector<Vec3> &f,
                        const std::vector<Vec3> &n, Vec fb);
  // Spread, minus the mean of the result (known analytically: sum_k f_k / box volume), so fb
  // has zero mean to round-off.
  PetscErrorCode SpreadMeanFree(const std::vector<Vec3> &X, const std::vector<Vec3> &f,
                                const std::vector<Vec3> &n, Vec fb);
  // U_k and W_k of eq. 21-22 from the face velocity u.
  PetscErrorCode Interpolate(Vec u, const std::vector<Vec3> &X, std::vector<Vec3> &U,
                             std::vector<Vec3> &W);
  int kernel_width() const { return m_; }

private:
  PetscErrorCode Fill(const Vec3 &value, Vec fb);
  PetscErrorCode AddSpread(const std::vector<Vec3> &X, const std::vector<Vec3> &f,
                           const std::vector<Vec3> &n, Vec fb);

  const Grid *grid_ = nullptr;
  int m_ = 1;
  std::vector<double> buffer_; // U and W of every node, summed over ranks in one reduction
};

} // namespace flagella
