// Fluid parameters and the periodic Stokes solver (DESIGN.md section 3):
//
//   -mu L u + G p = f,  D u = 0  on the MAC grid, mean(f) = 0.
//
// Applying D and using D G = L, D u = 0:  L p = D f.  Then each component of u solves
// mu L u = G p - f. Both are periodic Poisson problems, solved here as -L p = -D f and
// -L u_a = (f_a - (G p)_a) / mu with zero-mean gauges, by the scalar solvers of fluid.hpp.
#include "fluid.hpp"

#include <algorithm>
#include <cmath>

namespace flagella {

namespace {
const char *const solver_types[] = {"krylov", "fft", "FluidSolverType", "FLUID_SOLVER_", nullptr};
const char *const time_schemes[] = {"backward_euler", "crank_nicolson", "FluidTimeScheme", "FLUID_",
                                    nullptr};
} // namespace

PetscErrorCode FluidParamsFromOptions(MPI_Comm comm, const char *prefix, FluidParams &params) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, prefix, "Fluid model (Stokes or Navier-Stokes on the MAC grid)", "Fluid");
  PetscCall(PetscOptionsReal("-fluid_mu", "Viscosity mu, g/(um s)", "FluidParams", params.mu,
                             &params.mu, nullptr));
  PetscCall(PetscOptionsReal("-fluid_rho", "Density rho, g/um^3", "FluidParams", params.rho,
                             &params.rho, nullptr));
  PetscCall(PetscOptionsEnum(
      "-fluid_solver", "Linear solves: PETSc KSP (-pressure_, -velocity_ prefixes) or exact FFT",
      "FluidParams", solver_types, (PetscEnum)params.solver, (PetscEnum *)&params.solver, nullptr));
  PetscCall(PetscOptionsEnum("-fluid_time_scheme", "Navier-Stokes viscous time discretization",
                             "FluidParams", time_schemes, (PetscEnum)params.time_scheme,
                             (PetscEnum *)&params.time_scheme, nullptr));
  PetscCall(PetscOptionsBool("-fluid_advection",
                             "Navier-Stokes: include the explicit advection term rho u.grad u",
                             "FluidParams", params.advection, &params.advection, nullptr));
  PetscOptionsEnd();
  PetscCheck(params.mu > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-fluid_mu: viscosity must be positive, got %g", (double)params.mu);
  PetscCheck(params.rho > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-fluid_rho: density must be positive, got %g", (double)params.rho);
  PetscFunctionReturn(0);
}

PetscErrorCode FluidLinearSolversCreate(const Grid &grid, FluidSolverType type,
                                        PetscReal velocity_shift, FluidLinearSolvers &solvers) {
  PetscFunctionBeginUser;
  if (type == FLUID_SOLVER_FFT) {
    PetscCall(FftTransformCreate(grid, solvers.fft));
    PetscCall(FftPoissonSolverCreate(solvers.fft, 0, solvers.pressure));
    PetscCall(FftPoissonSolverCreate(solvers.fft, velocity_shift, solvers.velocity));
  } else {
    PetscCall(KrylovPoissonSolverCreate(grid, "pressure_", 0, solvers.pressure));
    PetscCall(KrylovPoissonSolverCreate(grid, "velocity_", velocity_shift, solvers.velocity));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FluidLinearSolversDestroy(FluidLinearSolvers &solvers) {
  PetscFunctionBeginUser;
  for (auto *s : {&solvers.pressure, &solvers.velocity})
    if (*s) {
      PetscCall((*s)->Destroy());
      s->reset();
    }
  PetscCall(FftTransformDestroy(solvers.fft));
  PetscFunctionReturn(0);
}

PetscErrorCode StokesSolver::Create(const Grid &grid, const FluidParams &params) {
  PetscFunctionBeginUser;
  PetscCheck(params.mu > 0, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "Stokes: viscosity must be positive, got %g", (double)params.mu);
  grid_ = &grid;
  params_ = params;
  PetscCall(FluidLinearSolversCreate(grid, params.solver, 0, solvers_));
  PetscCall(DMCreateGlobalVector(grid.cell, &p_));
  PetscCall(DMCreateGlobalVector(grid.cell, &rhs_));
  for (auto &uc : u_) PetscCall(DMCreateGlobalVector(grid.cell, &uc));
  PetscCall(DMCreateGlobalVector(grid.vec, &gp_));
  PetscCall(ResetInitialGuess());
  PetscFunctionReturn(0);
}

PetscErrorCode StokesSolver::ResetInitialGuess() {
  PetscFunctionBeginUser;
  PetscCall(VecSet(p_, 0));
  for (auto &uc : u_) PetscCall(VecSet(uc, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode StokesSolver::Solve(Vec f, Vec u, Vec p) {
  const PetscScalar *a;
  PetscInt n;

  PetscFunctionBeginUser;
  // The periodic Stokes problem has a solution only for mean(f) = 0. The mean of an f whose mean
  // was removed is round-off of order eps max|f|; 1e-10 leaves room for the sums of large grids.
  // One pass over f gives max|f| and the three component sums.
  std::array<PetscReal, 3> sum{};
  PetscReal fmax = 0;
  PetscCall(VecGetLocalSize(f, &n));
  PetscCall(VecGetArrayRead(f, &a));
  for (PetscInt i = 0; i < n; i += 3)
    for (PetscInt c = 0; c < 3; ++c) {
      const PetscReal v = PetscRealPart(a[i + c]);
      sum[c] += v;
      fmax = std::max(fmax, std::abs(v));
    }
  PetscCall(VecRestoreArrayRead(f, &a));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, sum.data(), 3, MPIU_REAL, MPI_SUM, grid_->comm));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &fmax, 1, MPIU_REAL, MPI_MAX, grid_->comm));
  for (PetscInt c = 0; c < 3; ++c) {
    const PetscReal mean = sum[c] / grid_->total_cells();
    PetscCheck(std::abs(mean) <= 1e-10 * fmax, grid_->comm, PETSC_ERR_ARG_WRONG,
               "Stokes: the force density must have zero mean on the periodic box, got "
               "mean(f_%c) = %g with max|f| = %g",
               (char)('x' + c), (double)mean, (double)fmax);
  }

  PetscCall(ApplyDivergence(*grid_, f, rhs_));
  PetscCall(VecScale(rhs_, -1));
  PetscCall(solvers_.pressure->Solve(rhs_, p_));
  iterations_[0] = solvers_.pressure->LastIterations();
  PetscCall(VecCopy(p_, p));

  PetscCall(ApplyGradient(*grid_, p_, gp_));
  PetscCall(VecAYPX(gp_, -1, f));
  PetscCall(VecScale(gp_, 1 / params_.mu));
  for (PetscInt c = 0; c < 3; ++c) {
    PetscCall(VecStrideGather(gp_, c, rhs_, INSERT_VALUES));
    PetscCall(solvers_.velocity->Solve(rhs_, u_[c]));
    iterations_[c + 1] = solvers_.velocity->LastIterations();
    PetscCall(VecStrideScatter(u_[c], c, u, INSERT_VALUES));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode StokesSolver::Destroy() {
  PetscFunctionBeginUser;
  PetscCall(FluidLinearSolversDestroy(solvers_));
  PetscCall(VecDestroy(&p_));
  PetscCall(VecDestroy(&rhs_));
  for (auto &uc : u_) PetscCall(VecDestroy(&uc));
  PetscCall(VecDestroy(&gp_));
  grid_ = nullptr;
  PetscFunctionReturn(0);
}

} // namespace flagella
