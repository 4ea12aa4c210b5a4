// Fluid models on the periodic MAC grid (DESIGN.md section 3; Lim & Peskin 2012, eq. 12-13).
//
// Stokes:        -mu L u + G p = f,  D u = 0,
//   solved by the periodic projection  L p = D f,  then  mu L u = G p - f  per component,
//   with mean(p) = 0 and mean(u) = 0 (mean(f) = 0 is required).
// Navier-Stokes: rho (u* - u^n)/dt = -rho A(u^n) + mu L u^theta + f,
//   u^theta = u* (backward Euler) or (u* + u^n)/2 (Crank-Nicolson), then the projection
//   L phi = D u*,  u^{n+1} = u* - G phi.
//
// Both are built on two scalar periodic solvers of (sigma I - L) x = b on the `cell` layout:
// the pressure solver (sigma = 0, options prefix -pressure_) and the velocity solver (sigma = 0
// for Stokes, rho/(mu dt) or 2 rho/(mu dt) for Navier-Stokes, options prefix -velocity_). Each
// is either a PETSc KSP on a DMDA (any KSP/PC from the command line) or an exact FFT solve of
// the same 7-point operator (-fluid_solver krylov|fft).
#pragma once

#include "grid.hpp"

#include <petscksp.h>

#include <array>
#include <memory>

namespace flagella {

enum FluidSolverType { FLUID_SOLVER_KRYLOV, FLUID_SOLVER_FFT };
enum FluidTimeScheme { FLUID_BACKWARD_EULER, FLUID_CRANK_NICOLSON };

struct FluidParams {
  PetscReal mu = 1e-6;   // viscosity, g/(um s)
  PetscReal rho = 1e-12; // density, g/um^3
  FluidSolverType solver = FLUID_SOLVER_KRYLOV;
  FluidTimeScheme time_scheme = FLUID_BACKWARD_EULER;
  PetscBool advection = PETSC_FALSE; // Navier-Stokes only: explicit centred u.grad u
};

// Reads -fluid_mu, -fluid_rho (both > 0), -fluid_solver, -fluid_time_scheme, -fluid_advection
// under `prefix` (may be null). `params` holds the defaults on input.
PetscErrorCode FluidParamsFromOptions(MPI_Comm comm, const char *prefix, FluidParams &params);

// Solves (sigma I - L) x = b for one scalar field with the parallel layout of grid.cell.
// For sigma = 0 the constant is projected out of b, and x is returned with mean zero.
// On input x is the initial guess (used by the Krylov solvers).
class PeriodicPoissonSolver {
public:
  virtual ~PeriodicPoissonSolver() = default;
  virtual PetscErrorCode Solve(Vec b, Vec x) = 0;
  virtual PetscErrorCode Destroy() = 0;
  virtual PetscInt LastIterations() const { return 0; }
};

// Exact solver by FFT (PETSc's FFTW interface); shared by the solvers of one fluid model.
// Caveat: PETSc's MatDestroy_FFTW calls fftw_mpi_cleanup(), which invalidates every other FFTW
// plan of the process, so only one FftTransform may be alive at a time.
class FftTransform;

// The two scalar solvers of a fluid model.
struct FluidLinearSolvers {
  std::unique_ptr<PeriodicPoissonSolver> pressure; // -L,  prefix -pressure_
  std::unique_ptr<PeriodicPoissonSolver> velocity; // sigma I - L,  prefix -velocity_
  FftTransform *fft = nullptr;
};
PetscErrorCode FluidLinearSolversCreate(const Grid &grid, FluidSolverType type,
                                        PetscReal velocity_shift, FluidLinearSolvers &solvers);
PetscErrorCode FluidLinearSolversDestroy(FluidLinearSolvers &solvers);

// KSP on a DMDA with the layout of grid.cell; options under `prefix`. Defaults: CG, rtol 1e-8,
// hypre PFMG (geometric multigrid -pc_type mg: levels down to >= 4 cells, SVD coarse solve).
PetscErrorCode KrylovPoissonSolverCreate(const Grid &grid, const char *prefix, PetscReal sigma,
                                         std::unique_ptr<PeriodicPoissonSolver> &solver);
PetscErrorCode FftTransformCreate(const Grid &grid, FftTransform *&fft);
PetscErrorCode FftTransformDestroy(FftTransform *&fft);
PetscErrorCode FftPoissonSolverCreate(FftTransform *fft, PetscReal sigma,
                                      std::unique_ptr<PeriodicPoissonSolver> &solver);

// Stokes solver. Keeps the previous p and u components as the initial guesses of the next solve.
class StokesSolver {
public:
  PetscErrorCode Create(const Grid &grid, const FluidParams &params);
  // f, u on grid.vec (faces), p on grid.cell. Errors if |mean(f)| is not round-off relative to
  // max|f|.
  PetscErrorCode Solve(Vec f, Vec u, Vec p);
  PetscErrorCode ResetInitialGuess();
  PetscErrorCode Destroy();
  // Iterations of the last pressure solve and of the three last velocity solves (0 for FFT).
  std::array<PetscInt, 4> LastIterations() const { return iterations_; }

private:
  const Grid *grid_ = nullptr;
  FluidParams params_;
  FluidLinearSolvers solvers_;
  Vec p_ = nullptr, rhs_ = nullptr;
  std::array<Vec, 3> u_{};
  Vec gp_ = nullptr;
  std::array<PetscInt, 4> iterations_{};
};

// Explicit second-order centred MAC discretization of the advection term A(u) = u.grad u.
// For component a at an a-face, u_a is differenced centrally over 2h along each direction b and
// u_b (b != a) is the average of the four b-faces around the a-face.
class Advection {
public:
  PetscErrorCode Create(const Grid &grid);
  PetscErrorCode Apply(Vec u, Vec a); // u, a on grid.vec; a = A(u)
  PetscErrorCode Destroy();

private:
  const Grid *grid_ = nullptr;
  DM box_ = nullptr; // dof 3, box stencil (the face averages need diagonal neighbours)
  Vec local_ = nullptr;
};

// Navier-Stokes time stepper owning u^n. The time step is fixed at Create (the velocity
// operator rho/(mu dt) - L is assembled for it).
class NavierStokes {
public:
  PetscErrorCode Create(const Grid &grid, const FluidParams &params, PetscReal dt);
  // u^n -> u^{n+1} with the body force f (on grid.vec) held over the step.
  PetscErrorCode Step(Vec f);
  Vec Velocity() const { return u_; } // u^n, on grid.vec; may be overwritten by the caller
  PetscReal TimeStep() const { return dt_; }
  PetscErrorCode Destroy();

private:
  const Grid *grid_ = nullptr;
  FluidParams params_;
  PetscReal dt_ = 0;
  FluidLinearSolvers solvers_;
  Advection advection_;
  Vec u_ = nullptr, rhs_ = nullptr, work_ = nullptr;
  Vec phi_ = nullptr, div_ = nullptr, comp_rhs_ = nullptr;
  std::array<Vec, 3> ustar_{};
};

} // namespace flagella
