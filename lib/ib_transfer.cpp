#include "ib_transfer.hpp"

#include "ib_kernel.hpp"

namespace flagella {

namespace {

// Grid coordinate shift of component `comp` of a staggering along direction d.
double Shift(Staggering where, int comp, int d) {
  if (where == Staggering::Cell) return 0.5;
  if (where == Staggering::Face) return d == comp ? 0.0 : 0.5;
  return d == comp ? 0.5 : 0.0;
}

PetscInt Wrap(PetscInt j, PetscInt n) {
  return ((j % n) + n) % n;
}

// Calls body(i, j, k, weight) for the owned grid points in the support of the kernel at X,
// for component comp; weight is delta_c(x - X) h^3.
template <class Body>
void ForSupport(const Grid &grid, int m, Staggering where, int comp, const Vec3 &X, Body body) {
  constexpr int max_width = 4 * 8;
  double w[3][max_width];
  PetscInt idx[3][max_width];
  int count[3];
  for (int d = 0; d < 3; ++d) {
    const double xi = X[d] / grid.h - Shift(where, comp, d);
    double wd[max_width];
    const int first = KernelWeights(xi, m, wd);
    count[d] = 0;
    for (int l = 0; l < 4 * m; ++l) {
      const PetscInt j = Wrap(first + l, grid.n[d]);
      if (j < grid.start[d] || j >= grid.start[d] + grid.size[d] || wd[l] == 0) continue;
      idx[d][count[d]] = j;
      w[d][count[d]++] = wd[l];
    }
  }
  for (int c = 0; c < count[2]; ++c)
    for (int b = 0; b < count[1]; ++b)
      for (int a = 0; a < count[0]; ++a)
        body(idx[0][a], idx[1][b], idx[2][c], w[0][a] * w[1][b] * w[2][c]);
}

} // namespace

PetscErrorCode SpreadPoints(const Grid &grid, int m, Staggering where, const std::vector<Vec3> &X,
                            const std::vector<Vec3> &value, Vec field) {
  PetscScalar ****a;
  const double inv_volume = 1 / grid.cell_volume();

  PetscFunctionBeginUser;
  PetscCheck(m >= 1 && m <= 8, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_kernel_width: must be an integer in [1, 8], got %d", m);
  PetscCall(DMDAVecGetArrayDOF(grid.vec, field, &a));
  for (size_t k = 0; k < X.size(); ++k)
    for (int comp = 0; comp < 3; ++comp) {
      const double v = value[k][comp] * inv_volume;
      if (v == 0) continue;
      ForSupport(grid, m, where, comp, X[k], [&](PetscInt i, PetscInt j, PetscInt kk, double w) {
        a[kk][j][i][comp] += v * w;
      });
    }
  PetscCall(DMDAVecRestoreArrayDOF(grid.vec, field, &a));
  PetscFunctionReturn(0);
}

PetscErrorCode InterpolatePoints(const Grid &grid, int m, Staggering where, Vec field,
                                 const std::vector<Vec3> &X, std::vector<Vec3> &out) {
  const PetscScalar ****a;

  PetscFunctionBeginUser;
  PetscCheck(m >= 1 && m <= 8, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_kernel_width: must be an integer in [1, 8], got %d", m);
  out.assign(X.size(), Vec3::Zero());
  PetscCall(DMDAVecGetArrayDOFRead(grid.vec, field, &a));
  for (size_t k = 0; k < X.size(); ++k)
    for (int comp = 0; comp < 3; ++comp) {
      double s = 0;
      ForSupport(grid, m, where, comp, X[k], [&](PetscInt i, PetscInt j, PetscInt kk, double w) {
        s += a[kk][j][i][comp] * w;
      });
      out[k][comp] = s;
    }
  PetscCall(DMDAVecRestoreArrayDOFRead(grid.vec, field, &a));
  if (!out.empty())
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, out.data()->data(), (int)(3 * out.size()), MPI_DOUBLE,
                               MPI_SUM, grid.comm));
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::Setup(const Grid &grid, int kernel_width) {
  PetscFunctionBeginUser;
  PetscCheck(kernel_width >= 1 && kernel_width <= 8, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_kernel_width: must be an integer in [1, 8], got %d", kernel_width);
  for (int d = 0; d < 3; ++d)
    PetscCheck(grid.n[d] >= 4 * kernel_width, grid.comm, PETSC_ERR_ARG_INCOMP,
               "-grid_n %" PetscInt_FMT " is too small for -ib_kernel_width %d: the kernel "
               "support (4 m cells) must fit in the periodic box",
               grid.n[d], kernel_width);
  grid_ = &grid;
  m_ = kernel_width;
  PetscCall(DMCreateGlobalVector(grid.vec, &edge_));
  PetscCall(DMCreateGlobalVector(grid.vec, &face_));
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::Destroy() {
  PetscFunctionBeginUser;
  PetscCall(VecDestroy(&edge_));
  PetscCall(VecDestroy(&face_));
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::Spread(const std::vector<Vec3> &X, const std::vector<Vec3> &f,
                                  const std::vector<Vec3> &n, Vec fb) {
  PetscFunctionBeginUser;
  PetscCall(VecSet(fb, 0));
  PetscCall(SpreadPoints(*grid_, m_, Staggering::Face, X, f, fb));
  PetscCall(VecSet(edge_, 0));
  PetscCall(SpreadPoints(*grid_, m_, Staggering::Edge, X, n, edge_));
  PetscCall(ApplyCurlEdgeToFace(*grid_, edge_, face_));
  PetscCall(VecAXPY(fb, 0.5, face_));
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::Interpolate(Vec u, const std::vector<Vec3> &X, std::vector<Vec3> &U,
                                       std::vector<Vec3> &W) {
  PetscFunctionBeginUser;
  PetscCall(InterpolatePoints(*grid_, m_, Staggering::Face, u, X, U));
  PetscCall(ApplyCurlFaceToEdge(*grid_, u, edge_));
  PetscCall(InterpolatePoints(*grid_, m_, Staggering::Edge, edge_, X, W));
  for (auto &w : W) w *= 0.5;
  PetscFunctionReturn(0);
}

} // namespace flagella
