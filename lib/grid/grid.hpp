// Periodic staggered (MAC) grid on a PETSc DMDA, and its discrete operators.
//
// N_x x N_y x N_z cells of one spacing h in a periodic box (DESIGN.md section 2). Every
// staggered field has N^3 values per component, so one DMDA layout serves them all; the
// index (i,j,k) owns the objects at or just above its lower corner:
//   cell   (i,j,k): ((i+1/2)h, (j+1/2)h, (k+1/2)h)       pressure, divergence
//   x-face (i,j,k): (i h, (j+1/2)h, (k+1/2)h)            u_x, f_x   (y-, z-faces likewise)
//   x-edge (i,j,k): ((i+1/2)h, j h, k h)                 omega_x, n_x (y-, z-edges likewise)
// Scalar cell fields live on `cell` (dof 1); face and edge vector fields live on `vec`
// (dof 3, component c of a point is entry c), which has the same parallel layout.
//
// Operators (second order, periodic), with (a,b,c) a cyclic permutation of (x,y,z),
// d_b^- the backward and d_b^+ the forward difference along b divided by h:
//   G   : cells -> faces   (G p)_a = d_a^- p
//   D   : faces -> cells   D u     = sum_a d_a^+ u_a
//   L   : 7-point Laplacian, L = D G on cells and componentwise on faces or edges
//   C_fe: faces -> edges   (C_fe u)_a = d_b^- u_c - d_c^- u_b
//   C_ef: edges -> faces   (C_ef n)_a = d_b^+ n_c - d_c^+ n_b
// They satisfy C_ef = C_fe^T, D C_ef = 0, C_fe G = 0 and <G p, u> = -<p, D u>.
#pragma once

#include <petscdmda.h>

#include <array>
#include <type_traits>

namespace flagella {

struct Grid {
  MPI_Comm comm = MPI_COMM_NULL;
  std::array<PetscInt, 3> n{};       // cells per direction
  std::array<PetscReal, 3> length{}; // box edge lengths (um)
  PetscReal h = 0;                   // the one grid spacing (um)
  DM cell = nullptr;                 // dof 1, periodic, star stencil of width 1
  DM vec = nullptr;                  // dof 3, same layout as `cell`
  std::array<PetscInt, 3> start{};   // first owned index per direction
  std::array<PetscInt, 3> size{};    // owned extent per direction

  PetscReal cell_volume() const { return h * h * h; }
  PetscInt total_cells() const { return n[0] * n[1] * n[2]; }
};

// Creates the DMDAs. On P > 1 ranks each owns a z-slab of whole x-y planes, in blocks of
// ceil(N_z / P) (the last one smaller), as FFTW's MPI transforms need; when that would leave a
// rank without planes, PETSc chooses. Errors (naming the option) when a count is < 4 or the
// spacings length[d]/n[d] differ by more than round-off.
PetscErrorCode GridCreate(MPI_Comm comm, std::array<PetscInt, 3> n, std::array<PetscReal, 3> length,
                          Grid &grid);
// Reads -grid_n N | Nx,Ny,Nz (default 128) and -domain_length L | Lx,Ly,Lz (default 10 um)
// from the options database under `prefix`.
PetscErrorCode GridSizeFromOptions(MPI_Comm comm, const char *prefix, std::array<PetscInt, 3> &n,
                                   std::array<PetscReal, 3> &length);
// GridSizeFromOptions, then GridCreate.
PetscErrorCode GridCreateFromOptions(MPI_Comm comm, const char *prefix, Grid &grid);
PetscErrorCode GridDestroy(Grid &grid);

// The operators act on global Vecs of `cell` (scalar) or `vec` (faces/edges). Output and
// input must be different Vecs.
PetscErrorCode ApplyGradient(const Grid &grid, Vec p, Vec gp);        // cells -> faces
PetscErrorCode ApplyDivergence(const Grid &grid, Vec u, Vec du);      // faces -> cells
PetscErrorCode ApplyLaplacian(const Grid &grid, Vec p, Vec lp);       // cells -> cells
PetscErrorCode ApplyVectorLaplacian(const Grid &grid, Vec u, Vec lu); // componentwise on `vec`
PetscErrorCode ApplyCurlFaceToEdge(const Grid &grid, Vec u, Vec w);   // C_fe
PetscErrorCode ApplyCurlEdgeToFace(const Grid &grid, Vec n, Vec c);   // C_ef

// Calls body(i, j, k) for start <= (i, j, k) < start + size, i fastest. A body that returns a
// PetscErrorCode stops the loop at its first error, which is returned.
template <class Body>
PetscErrorCode ForBox(const std::array<PetscInt, 3> &start, const std::array<PetscInt, 3> &size,
                      Body body) {
  PetscFunctionBeginUser;
  for (PetscInt k = start[2]; k < start[2] + size[2]; ++k)
    for (PetscInt j = start[1]; j < start[1] + size[1]; ++j)
      for (PetscInt i = start[0]; i < start[0] + size[0]; ++i)
        if constexpr (std::is_void_v<decltype(body(i, j, k))>)
          body(i, j, k);
        else
          PetscCall(body(i, j, k));
  PetscFunctionReturn(0);
}
// ForBox over the (i, j, k) this rank owns.
template <class Body> PetscErrorCode ForOwned(const Grid &grid, Body body) {
  return ForBox(grid.start, grid.size, body);
}

// Ghost-updates the global Vec `global` of `dm` into a local Vec taken with DMGetLocalVector
// (give it back with DMRestoreLocalVector).
PetscErrorCode GridGetGhosted(DM dm, Vec global, Vec *local);
// Subtracts from each component of the dof-3 field v (on grid.vec) its mean over the grid.
PetscErrorCode RemoveComponentMeans(const Grid &grid, Vec v);

// Physical coordinates of grid object (i,j,k): for a cell, component c of a face, or
// component c of an edge.
enum class Staggering { Cell, Face, Edge };
std::array<PetscReal, 3> GridPoint(const Grid &grid, Staggering where, PetscInt comp, PetscInt i,
                                   PetscInt j, PetscInt k);

} // namespace flagella
