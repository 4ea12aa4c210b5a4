// Periodic MAC grid and its second-order difference operators (DESIGN.md section 2).
#include "grid/grid.hpp"

#include <cmath>
#include <type_traits>
#include <vector>

namespace flagella {

namespace {

// Unit offsets along each direction, in (i, j, k) order.
constexpr PetscInt unit[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

// Whether an array of DMDAVecGetArray* is one of grid.vec, indexed [k][j][i][c] (PetscScalar ****),
// rather than one of grid.cell, indexed [k][j][i] (PetscScalar ***).
template <class Array>
constexpr bool per_component =
    std::is_pointer_v<std::remove_pointer_t<std::remove_pointer_t<std::remove_pointer_t<Array>>>>;

// The frame of every operator: ghosts `in`, takes the arrays of the ghosted input into `a` and of
// `out` into `b` (on grid.vec or grid.cell by their types), calls body(i, j, k) on the owned
// indices and gives the arrays back.
template <class In, class Out, class Body>
PetscErrorCode ForOwnedGhosted(const Grid &grid, Vec in, In &a, Vec out, Out &b, Body body) {
  constexpr bool in_vec = per_component<In>, out_vec = per_component<Out>;
  DM in_dm = in_vec ? grid.vec : grid.cell, out_dm = out_vec ? grid.vec : grid.cell;
  Vec local;
  PetscFunctionBeginUser;
  PetscCall(GridGetGhosted(in_dm, in, &local));
  PetscCall(in_vec ? DMDAVecGetArrayDOFRead(in_dm, local, &a)
                   : DMDAVecGetArrayRead(in_dm, local, &a));
  PetscCall(out_vec ? DMDAVecGetArrayDOF(out_dm, out, &b) : DMDAVecGetArray(out_dm, out, &b));
  PetscCall(ForOwned(grid, body));
  PetscCall(out_vec ? DMDAVecRestoreArrayDOF(out_dm, out, &b)
                    : DMDAVecRestoreArray(out_dm, out, &b));
  PetscCall(in_vec ? DMDAVecRestoreArrayDOFRead(in_dm, local, &a)
                   : DMDAVecRestoreArrayRead(in_dm, local, &a));
  PetscCall(DMRestoreLocalVector(in_dm, &local));
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode GridGetGhosted(DM dm, Vec global, Vec *local) {
  PetscFunctionBeginUser;
  PetscCall(DMGetLocalVector(dm, local));
  PetscCall(DMGlobalToLocalBegin(dm, global, INSERT_VALUES, *local));
  PetscCall(DMGlobalToLocalEnd(dm, global, INSERT_VALUES, *local));
  PetscFunctionReturn(0);
}

PetscErrorCode RemoveComponentMeans(const Grid &grid, Vec v) {
  PetscScalar sum[3], *a;
  PetscInt n;
  PetscFunctionBeginUser;
  PetscCall(VecStrideSumAll(v, sum));
  PetscCall(VecGetLocalSize(v, &n));
  PetscCall(VecGetArray(v, &a));
  const PetscReal cells = (PetscReal)grid.total_cells();
  for (PetscInt i = 0; i < n; ++i) a[i] -= sum[i % 3] / cells;
  PetscCall(VecRestoreArray(v, &a));
  PetscFunctionReturn(0);
}

namespace {

// The checks of GridCreate's arguments, which are the options of GridSizeFromOptions.
PetscErrorCode CheckGridSize(MPI_Comm comm, const std::array<PetscInt, 3> &n,
                             const std::array<PetscReal, 3> &length) {
  PetscFunctionBeginUser;
  for (int d = 0; d < 3; ++d) {
    PetscCheck(n[d] >= 4, comm, PETSC_ERR_ARG_OUTOFRANGE,
               "-grid_n: need at least 4 cells per direction, got %" PetscInt_FMT
               " in direction %d",
               n[d], d);
    PetscCheck(length[d] > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
               "-domain_length: must be positive, got %g in direction %d", (double)length[d], d);
  }
  const PetscReal h = length[0] / n[0];
  for (int d = 1; d < 3; ++d)
    PetscCheck(std::abs(length[d] / n[d] - h) <= 1e-12 * h, comm, PETSC_ERR_ARG_INCOMP,
               "-grid_n / -domain_length: the grid spacing must be the same in every direction "
               "(the delta function width is a multiple of one h); got h = %g in x but %g in "
               "direction %d",
               (double)h, (double)(length[d] / n[d]), d);
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode GridCreate(MPI_Comm comm, std::array<PetscInt, 3> n, std::array<PetscReal, 3> length,
                          Grid &grid) {
  PetscFunctionBeginUser;
  PetscCall(CheckGridSize(comm, n, length));
  const PetscReal h = length[0] / n[0];
  grid.comm = comm;
  grid.n = n;
  grid.length = length;
  grid.h = h;
  // z-slabs of ceil(N_z / ranks) planes, the distribution of FFTW's MPI transforms, when that
  // leaves no rank empty; PETSc's choice otherwise (the FFT path then refuses the grid).
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const PetscInt block = (n[2] + size - 1) / size;
  std::vector<PetscInt> lz;
  if (size > 1 && (size - 1) * block < n[2]) {
    lz.assign(size, block);
    lz.back() = n[2] - (size - 1) * block;
  }
  const PetscInt slabs = lz.empty() ? PETSC_DECIDE : 1;
  PetscCall(DMDACreate3d(comm, DM_BOUNDARY_PERIODIC, DM_BOUNDARY_PERIODIC, DM_BOUNDARY_PERIODIC,
                         DMDA_STENCIL_STAR, n[0], n[1], n[2], slabs, slabs,
                         lz.empty() ? PETSC_DECIDE : size, 1, 1, nullptr, nullptr,
                         lz.empty() ? nullptr : lz.data(), &grid.cell));
  PetscCall(DMSetUp(grid.cell));
  PetscCall(DMDASetUniformCoordinates(grid.cell, 0, length[0], 0, length[1], 0, length[2]));
  PetscCall(DMDACreateCompatibleDMDA(grid.cell, 3, &grid.vec));
  PetscCall(DMDAGetCorners(grid.cell, &grid.start[0], &grid.start[1], &grid.start[2], &grid.size[0],
                           &grid.size[1], &grid.size[2]));
  PetscFunctionReturn(0);
}

PetscErrorCode GridSizeFromOptions(MPI_Comm comm, const char *prefix, std::array<PetscInt, 3> &size,
                                   std::array<PetscReal, 3> &edge) {
  PetscInt n[3] = {128, 128, 128}, nn = 3;
  PetscReal length[3] = {10, 10, 10};
  PetscInt nl = 3;
  PetscBool set_n = PETSC_FALSE, set_l = PETSC_FALSE;

  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, prefix, "Periodic fluid grid", "Grid");
  PetscCall(PetscOptionsIntArray("-grid_n", "Cells per direction: N or Nx,Ny,Nz", "GridCreate", n,
                                 &nn, &set_n));
  PetscCall(PetscOptionsRealArray("-domain_length", "Periodic box edge (um): L or Lx,Ly,Lz",
                                  "GridCreate", length, &nl, &set_l));
  PetscOptionsEnd();
  PetscCheck(!set_n || nn == 1 || nn == 3, comm, PETSC_ERR_ARG_SIZ,
             "-grid_n: give 1 or 3 values, got %" PetscInt_FMT, nn);
  PetscCheck(!set_l || nl == 1 || nl == 3, comm, PETSC_ERR_ARG_SIZ,
             "-domain_length: give 1 or 3 values, got %" PetscInt_FMT, nl);
  if (set_n && nn == 1) n[1] = n[2] = n[0];
  if (set_l && nl == 1) length[1] = length[2] = length[0];
  size = {n[0], n[1], n[2]};
  edge = {length[0], length[1], length[2]};
  PetscCall(CheckGridSize(comm, size, edge));
  PetscFunctionReturn(0);
}

PetscErrorCode GridCreateFromOptions(MPI_Comm comm, const char *prefix, Grid &grid) {
  std::array<PetscInt, 3> n;
  std::array<PetscReal, 3> length;
  PetscFunctionBeginUser;
  PetscCall(GridSizeFromOptions(comm, prefix, n, length));
  PetscCall(GridCreate(comm, n, length, grid));
  PetscFunctionReturn(0);
}

PetscErrorCode GridDestroy(Grid &grid) {
  PetscFunctionBeginUser;
  PetscCall(DMDestroy(&grid.vec));
  PetscCall(DMDestroy(&grid.cell));
  PetscFunctionReturn(0);
}

PetscErrorCode ApplyGradient(const Grid &grid, Vec p, Vec gp) {
  const PetscScalar ***a;
  PetscScalar ****g;
  const PetscReal ih = 1 / grid.h;
  return ForOwnedGhosted(grid, p, a, gp, g, [&](PetscInt i, PetscInt j, PetscInt k) {
    for (int d = 0; d < 3; ++d)
      g[k][j][i][d] = (a[k][j][i] - a[k - unit[d][2]][j - unit[d][1]][i - unit[d][0]]) * ih;
  });
}

PetscErrorCode ApplyDivergence(const Grid &grid, Vec u, Vec du) {
  const PetscScalar ****a;
  PetscScalar ***out;
  const PetscReal ih = 1 / grid.h;
  return ForOwnedGhosted(grid, u, a, du, out, [&](PetscInt i, PetscInt j, PetscInt k) {
    PetscScalar s = 0;
    for (int d = 0; d < 3; ++d)
      s += a[k + unit[d][2]][j + unit[d][1]][i + unit[d][0]][d] - a[k][j][i][d];
    out[k][j][i] = s * ih;
  });
}

PetscErrorCode ApplyLaplacian(const Grid &grid, Vec p, Vec lp) {
  const PetscScalar ***a;
  PetscScalar ***out;
  const PetscReal ih2 = 1 / (grid.h * grid.h);
  return ForOwnedGhosted(grid, p, a, lp, out, [&](PetscInt i, PetscInt j, PetscInt k) {
    out[k][j][i] = (a[k][j][i - 1] + a[k][j][i + 1] + a[k][j - 1][i] + a[k][j + 1][i] +
                    a[k - 1][j][i] + a[k + 1][j][i] - 6 * a[k][j][i]) *
                   ih2;
  });
}

PetscErrorCode ApplyVectorLaplacian(const Grid &grid, Vec u, Vec lu) {
  const PetscScalar ****a;
  PetscScalar ****out;
  const PetscReal ih2 = 1 / (grid.h * grid.h);
  return ForOwnedGhosted(grid, u, a, lu, out, [&](PetscInt i, PetscInt j, PetscInt k) {
    for (int c = 0; c < 3; ++c)
      out[k][j][i][c] =
          (a[k][j][i - 1][c] + a[k][j][i + 1][c] + a[k][j - 1][i][c] + a[k][j + 1][i][c] +
           a[k - 1][j][i][c] + a[k + 1][j][i][c] - 6 * a[k][j][i][c]) *
          ih2;
  });
}

namespace {

// Shared body of the two curls: out_a = s (v_c(i) - v_c(i - s e_b)) - s (v_b(i) - v_b(i - s e_c)),
// divided by h, with s = +1 for C_fe (backward differences) and s = -1 for C_ef (forward).
PetscErrorCode ApplyCurl(const Grid &grid, Vec in, Vec outv, int s) {
  const PetscScalar ****a;
  PetscScalar ****out;
  const PetscReal ih = 1 / grid.h;
  return ForOwnedGhosted(grid, in, a, outv, out, [&](PetscInt i, PetscInt j, PetscInt k) {
    for (int ca = 0; ca < 3; ++ca) {
      const int cb = (ca + 1) % 3, cc = (ca + 2) % 3;
      const auto &eb = unit[cb], &ec = unit[cc];
      const PetscScalar dvc = a[k][j][i][cc] - a[k - s * eb[2]][j - s * eb[1]][i - s * eb[0]][cc];
      const PetscScalar dvb = a[k][j][i][cb] - a[k - s * ec[2]][j - s * ec[1]][i - s * ec[0]][cb];
      out[k][j][i][ca] = s * (dvc - dvb) * ih;
    }
  });
}

} // namespace

PetscErrorCode ApplyCurlFaceToEdge(const Grid &grid, Vec u, Vec w) {
  return ApplyCurl(grid, u, w, +1);
}

PetscErrorCode ApplyCurlEdgeToFace(const Grid &grid, Vec n, Vec c) {
  return ApplyCurl(grid, n, c, -1);
}

std::array<PetscReal, 3> GridPoint(const Grid &grid, Staggering where, PetscInt comp, PetscInt i,
                                   PetscInt j, PetscInt k) {
  const PetscInt idx[3] = {i, j, k};
  std::array<PetscReal, 3> x{};
  for (int d = 0; d < 3; ++d) {
    PetscReal shift = 0.5;
    if (where == Staggering::Face && d == comp) shift = 0;
    if (where == Staggering::Edge && d != comp) shift = 0;
    x[d] = (idx[d] + shift) * grid.h;
  }
  return x;
}

} // namespace flagella
