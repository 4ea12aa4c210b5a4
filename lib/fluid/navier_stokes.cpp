// Navier-Stokes time stepping on the periodic MAC grid (Lim & Peskin 2012, eq. 12-13;
// DESIGN.md section 3):
//
//   rho (u* - u^n)/dt = -rho A(u^n) + mu L u^theta + f,
//   u^theta = u* (backward Euler) or (u* + u^n)/2 (Crank-Nicolson),
//   L phi = D u*,  u^{n+1} = u* - G phi   (so D u^{n+1} = 0).
//
// Divided by mu, the viscous step is a shifted Poisson problem per velocity component:
//   BE: (sigma - L) u* = sigma u^n + (f - rho A)/mu,            sigma = rho/(mu dt),
//   CN: (sigma - L) u* = sigma u^n + L u^n + 2 (f - rho A)/mu,   sigma = 2 rho/(mu dt),
// solved by the velocity solver (nonsingular; the mean of u moves with mean(f)/rho, as it
// should in a periodic box). The projection is the pressure solve -L phi = -D u*. The FFT path
// applies both at once: u^{n+1} = P (sigma - L)^{-1} rhs.
//
// Advection (optional, explicit): A(u)_a = sum_b ubar_b (u_a(+e_b) - u_a(-e_b)) / (2h) at the
// a-faces, with ubar_a = u_a and, for b != a, ubar_b the mean of the four b-faces around the
// a-face: offsets 0, -e_a, +e_b, +e_b - e_a. Second order for smooth fields.
#include "fluid/fluid.hpp"

namespace flagella {

PetscErrorCode Advection::Create(const Grid &grid) {
  PetscInt m[3];
  DMBoundaryType bx, by, bz;
  const PetscInt *lx, *ly, *lz;

  PetscFunctionBeginUser;
  grid_ = &grid;
  PetscCall(DMDAGetInfo(grid.cell, nullptr, nullptr, nullptr, nullptr, &m[0], &m[1], &m[2], nullptr,
                        nullptr, &bx, &by, &bz, nullptr));
  PetscCall(DMDAGetOwnershipRanges(grid.cell, &lx, &ly, &lz));
  PetscCall(DMDACreate3d(grid.comm, bx, by, bz, DMDA_STENCIL_BOX, grid.n[0], grid.n[1], grid.n[2],
                         m[0], m[1], m[2], 3, 1, lx, ly, lz, &box_));
  PetscCall(DMSetUp(box_));
  PetscCall(DMCreateLocalVector(box_, &local_));
  PetscFunctionReturn(0);
}

PetscErrorCode Advection::Apply(Vec u, Vec a) {
  const PetscScalar ****v;
  PetscScalar ****out;
  const Grid &g = *grid_;
  const PetscReal i2h = 1 / (2 * g.h);

  PetscFunctionBeginUser;
  PetscCall(DMGlobalToLocalBegin(box_, u, INSERT_VALUES, local_));
  PetscCall(DMGlobalToLocalEnd(box_, u, INSERT_VALUES, local_));
  PetscCall(DMDAVecGetArrayDOFRead(box_, local_, &v));
  PetscCall(DMDAVecGetArrayDOF(g.vec, a, &out));
  const PetscInt e[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  PetscCall(ForOwned(g, [&](PetscInt i, PetscInt j, PetscInt k) {
    for (int c = 0; c < 3; ++c) {
      PetscScalar s = 0;
      for (int b = 0; b < 3; ++b) {
        const auto at = [&](PetscInt di, PetscInt dj, PetscInt dk, int comp) {
          return v[k + dk][j + dj][i + di][comp];
        };
        PetscScalar ub;
        if (b == c) {
          ub = at(0, 0, 0, c);
        } else {
          ub = 0.25 * (at(0, 0, 0, b) + at(-e[c][0], -e[c][1], -e[c][2], b) +
                       at(e[b][0], e[b][1], e[b][2], b) +
                       at(e[b][0] - e[c][0], e[b][1] - e[c][1], e[b][2] - e[c][2], b));
        }
        s += ub * (at(e[b][0], e[b][1], e[b][2], c) - at(-e[b][0], -e[b][1], -e[b][2], c)) * i2h;
      }
      out[k][j][i][c] = s;
    }
  }));
  PetscCall(DMDAVecRestoreArrayDOF(g.vec, a, &out));
  PetscCall(DMDAVecRestoreArrayDOFRead(box_, local_, &v));
  PetscFunctionReturn(0);
}

PetscErrorCode Advection::Destroy() {
  PetscFunctionBeginUser;
  PetscCall(VecDestroy(&local_));
  PetscCall(DMDestroy(&box_));
  grid_ = nullptr;
  PetscFunctionReturn(0);
}

PetscErrorCode NavierStokes::Create(const Grid &grid, const FluidParams &params, PetscReal dt) {
  PetscFunctionBeginUser;
  PetscCheck(dt > 0, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "Navier-Stokes: time step must be positive, got %g", (double)dt);
  PetscCheck(params.mu > 0 && params.rho > 0, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "Navier-Stokes: mu and rho must be positive, got mu = %g, rho = %g", (double)params.mu,
             (double)params.rho);
  grid_ = &grid;
  params_ = params;
  dt_ = dt;
  const PetscReal sigma =
      (params.time_scheme == FLUID_CRANK_NICOLSON ? 2 : 1) * params.rho / (params.mu * dt);
  PetscCall(FluidLinearSolversCreate(grid, params, sigma, solvers_));
  if (params.advection) PetscCall(advection_.Create(grid));
  PetscCall(DMCreateGlobalVector(grid.vec, &u_));
  PetscCall(DMCreateGlobalVector(grid.vec, &rhs_));
  PetscCall(DMCreateGlobalVector(grid.vec, &work_));
  PetscCall(VecSet(u_, 0));
  if (!solvers_.fft) { // the composed Krylov solves' work Vecs and initial guesses
    PetscCall(DMCreateGlobalVector(grid.cell, &phi_));
    PetscCall(DMCreateGlobalVector(grid.cell, &div_));
    PetscCall(DMCreateGlobalVector(grid.cell, &comp_rhs_));
    for (auto &uc : ustar_) PetscCall(DMCreateGlobalVector(grid.cell, &uc));
    PetscCall(VecSet(phi_, 0));
    for (auto &uc : ustar_) PetscCall(VecSet(uc, 0));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode NavierStokes::Step(Vec f) {
  const bool cn = params_.time_scheme == FLUID_CRANK_NICOLSON;
  const PetscReal sigma = (cn ? 2 : 1) * params_.rho / (params_.mu * dt_);

  PetscFunctionBeginUser;
  // rhs = sigma u^n [+ L u^n] + (1 or 2) (f - rho A(u^n)) / mu
  PetscCall(VecCopy(f, rhs_));
  if (params_.advection) {
    PetscCall(advection_.Apply(u_, work_));
    PetscCall(VecAXPY(rhs_, -params_.rho, work_));
  }
  PetscCall(VecScale(rhs_, (cn ? 2 : 1) / params_.mu));
  PetscCall(VecAXPY(rhs_, sigma, u_));
  if (cn) {
    PetscCall(ApplyVectorLaplacian(*grid_, u_, work_));
    PetscCall(VecAXPY(rhs_, 1, work_));
  }
  if (solvers_.fft) { // u^{n+1} = P (sigma I - L)^{-1} rhs at once
    PetscCall(FftSolveProjected(solvers_.fft, sigma, 1, rhs_, u_));
    PetscFunctionReturn(0);
  }
  // Viscous step, component by component; u* goes to work_.
  for (PetscInt c = 0; c < 3; ++c) {
    PetscCall(VecStrideGather(rhs_, c, comp_rhs_, INSERT_VALUES));
    PetscCall(solvers_.velocity->Solve(comp_rhs_, ustar_[c]));
    PetscCall(VecStrideScatter(ustar_[c], c, work_, INSERT_VALUES));
  }
  // Projection: -L phi = -D u*, u^{n+1} = u* - G phi.
  PetscCall(ApplyDivergence(*grid_, work_, div_));
  PetscCall(VecScale(div_, -1));
  PetscCall(solvers_.pressure->Solve(div_, phi_));
  PetscCall(ApplyGradient(*grid_, phi_, rhs_));
  PetscCall(VecWAXPY(u_, -1, rhs_, work_));
  PetscFunctionReturn(0);
}

PetscErrorCode NavierStokes::Destroy() {
  PetscFunctionBeginUser;
  PetscCall(FluidLinearSolversDestroy(solvers_));
  PetscCall(advection_.Destroy());
  for (Vec *v : {&u_, &rhs_, &work_, &phi_, &div_, &comp_rhs_}) PetscCall(VecDestroy(v));
  for (auto &uc : ustar_) PetscCall(VecDestroy(&uc));
  grid_ = nullptr;
  PetscFunctionReturn(0);
}

} // namespace flagella
