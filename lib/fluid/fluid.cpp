// Fluid parameters and the periodic Stokes solver (DESIGN.md section 3):
//
//   -mu L u + G p = f,  D u = 0  on the MAC grid, mean(f) = 0.
//
// Applying D and using D G = L, D u = 0:  L p = D f.  Then each component of u solves
// mu L u = G p - f. The Krylov path solves these periodic Poisson problems in turn, as
// -L p = -D f and -L u_a = (f_a - (G p)_a) / mu with zero-mean gauges; the FFT path applies
// u = P (-L)^+ f / mu at once and computes p only when asked.
#include "fluid/fluid.hpp"

#include <algorithm>
#include <cmath>

namespace flagella {

namespace {
const char *const model_types[] = {"stokes",         "navier_stokes", "none",
                                   "FluidModelType", "FLUID_MODEL_",  nullptr};
const char *const solver_types[] = {"krylov", "fft", "FluidSolverType", "FLUID_SOLVER_", nullptr};
const char *const time_schemes[] = {"backward_euler", "crank_nicolson", "FluidTimeScheme", "FLUID_",
                                    nullptr};
const char *const plan_rigors[] = {"estimate",     "measure",   "patient",
                                   "FftPlanRigor", "FFT_PLAN_", nullptr};
} // namespace

PetscErrorCode FluidParamsFromOptions(MPI_Comm comm, const char *prefix, FluidParams &params) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, prefix, "Fluid model (Stokes or Navier-Stokes on the MAC grid)", "Fluid");
  PetscCall(PetscOptionsEnum(
      "-fluid_model", "Fluid model: stokes, navier_stokes, or none (local drag)", "FluidParams",
      model_types, (PetscEnum)params.model, (PetscEnum *)&params.model, nullptr));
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
  PetscCall(PetscOptionsInt("-fft_threads",
                            "Threads per rank of -fluid_solver fft (OpenMP over grid planes, "
                            "FFTW's in the MPI transposes)",
                            "FluidParams", params.fft_threads, &params.fft_threads, nullptr));
  PetscCall(PetscOptionsEnum("-fft_plan_rigor",
                             "How long FFTW searches for the fastest transforms at set-up "
                             "(patient: seconds at 128^3, 5-20 % faster solves than measure)",
                             "FluidParams", plan_rigors, (PetscEnum)params.fft_rigor,
                             (PetscEnum *)&params.fft_rigor, nullptr));
  char wisdom[PETSC_MAX_PATH_LEN];
  PetscCall(PetscStrncpy(wisdom, params.fft_wisdom.c_str(), sizeof(wisdom)));
  PetscCall(PetscOptionsString("-fft_wisdom",
                               "FFTW wisdom file: read before planning if it exists, written after "
                               "(runs sharing it plan identically, so a restart in a new process "
                               "continues bit for bit)",
                               "FluidParams", wisdom, wisdom, sizeof(wisdom), nullptr));
  params.fft_wisdom = wisdom;
  PetscOptionsEnd();
  PetscCheck(params.fft_threads >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-fft_threads: need at least 1 thread, got %" PetscInt_FMT, params.fft_threads);
  PetscCheck(params.mu > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-fluid_mu: viscosity must be positive, got %g", (double)params.mu);
  PetscCheck(params.rho > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-fluid_rho: density must be positive, got %g", (double)params.rho);
  PetscFunctionReturn(0);
}

PetscErrorCode FluidLinearSolversCreate(const Grid &grid, const FluidParams &params,
                                        PetscReal velocity_shift, FluidLinearSolvers &solvers) {
  PetscFunctionBeginUser;
  if (params.solver == FLUID_SOLVER_FFT) {
    PetscCall(FftTransformCreate(grid, params, solvers.fft));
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
  PetscCall(FluidLinearSolversCreate(grid, params, 0, solvers_));
  PetscCall(DMCreateGlobalVector(grid.cell, &p_));
  PetscCall(DMCreateGlobalVector(grid.cell, &rhs_));
  if (!solvers_.fft) { // the composed Krylov solves' work Vecs and initial guesses
    for (auto &uc : u_) PetscCall(DMCreateGlobalVector(grid.cell, &uc));
    PetscCall(DMCreateGlobalVector(grid.vec, &gp_));
  }
  PetscCall(ResetInitialGuess());
  PetscFunctionReturn(0);
}

PetscErrorCode StokesSolver::ResetInitialGuess() {
  PetscFunctionBeginUser;
  PetscCall(VecSet(p_, 0));
  for (auto &uc : u_)
    if (uc) PetscCall(VecSet(uc, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode StokesSolver::Solve(Vec f, Vec u) {
  PetscFunctionBeginUser;
  // The periodic Stokes problem has a solution only for mean(f) = 0. The mean of an f whose mean
  // was removed is round-off of order eps max|f|; 1e-10 leaves room for the sums of large grids.
  // The FFT path reads the sums and rms|f| (<= max|f|) off the spectrum, the Krylov path makes
  // one pass over f for the sums and max|f|.
  std::array<PetscReal, 3> sum{}, scale{};
  const char *scale_name = "rms|f|";
  if (solvers_.fft) {
    FftInputMoments moments;
    PetscCall(FftSolveProjected(solvers_.fft, 0, 1 / params_.mu, f, u, &moments));
    sum = moments.sum;
    for (int c = 0; c < 3; ++c) scale[c] = std::sqrt(moments.energy[c]) / grid_->total_cells();
  } else {
    const PetscScalar *a;
    PetscInt n;
    scale_name = "max|f|";
    PetscCall(VecGetLocalSize(f, &n));
    PetscCall(VecGetArrayRead(f, &a));
    for (PetscInt i = 0; i < n; i += 3)
      for (PetscInt c = 0; c < 3; ++c) {
        const PetscReal v = PetscRealPart(a[i + c]);
        sum[c] += v;
        scale[0] = std::max(scale[0], std::abs(v));
      }
    PetscCall(VecRestoreArrayRead(f, &a));
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, sum.data(), 3, MPIU_REAL, MPI_SUM, grid_->comm));
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &scale[0], 1, MPIU_REAL, MPI_MAX, grid_->comm));
    scale[1] = scale[2] = scale[0];
  }
  for (PetscInt c = 0; c < 3; ++c) {
    const PetscReal mean = sum[c] / grid_->total_cells();
    PetscCheck(std::abs(mean) <= 1e-10 * scale[c], grid_->comm, PETSC_ERR_ARG_WRONG,
               "Stokes: the force density must have zero mean on the periodic box, got "
               "mean(f_%c) = %g with %s = %g",
               (char)('x' + c), (double)mean, scale_name, (double)scale[c]);
  }
  if (solvers_.fft) PetscFunctionReturn(0);

  PetscCall(ApplyDivergence(*grid_, f, rhs_));
  PetscCall(VecScale(rhs_, -1));
  PetscCall(solvers_.pressure->Solve(rhs_, p_));
  iterations_[0] = solvers_.pressure->LastIterations();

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

PetscErrorCode StokesSolver::Pressure(Vec f, Vec p) {
  PetscFunctionBeginUser;
  PetscCall(ApplyDivergence(*grid_, f, rhs_));
  PetscCall(VecScale(rhs_, -1));
  PetscCall(solvers_.pressure->Solve(rhs_, p_)); // warm-started from the last p (Krylov)
  PetscCall(VecCopy(p_, p));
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
