// Fluid models on the periodic MAC grid (DESIGN.md section 3; Lim & Peskin 2012, eq. 12-13).
//
// Stokes:        -mu L u + G p = f,  D u = 0,
//   i.e. u = P (-L)^+ f / mu with P = I - G L^+ D the discrete Leray projection, and
//   p = L^+ D f; mean(p) = 0 and mean(u) = 0 (mean(f) = 0 is required).
// Navier-Stokes: rho (u* - u^n)/dt = -rho A(u^n) + mu L u^theta + f,
//   u^theta = u* (backward Euler) or (u* + u^n)/2 (Crank-Nicolson), then the projection
//   L phi = D u*,  u^{n+1} = u* - G phi,  i.e. u^{n+1} = P (sigma I - L)^{-1} r.
//
// Two ways to solve them (-fluid_solver krylov|fft):
// - krylov: composed of scalar periodic solves of (sigma I - L) x = b on the `cell` layout, each a
//   PETSc KSP on a DMDA (any KSP/PC from the command line): the pressure solver (sigma = 0,
//   options prefix -pressure_) and the velocity solver (sigma = 0 for Stokes, rho/(mu dt) or
//   2 rho/(mu dt) for Navier-Stokes, prefix -velocity_), one per velocity component.
// - fft: the whole operator P (sigma I - L)^+ applied in Fourier space to the three components
//   at once (poisson_fft.cpp): three real-to-complex transforms, one pointwise pass, three
//   complex-to-real transforms. The pressure is computed only when asked for (output).
#pragma once

#include "grid/grid.hpp"

#include <petscksp.h>

#include <array>
#include <memory>
#include <string>

namespace flagella {

enum FluidModelType { FLUID_MODEL_STOKES, FLUID_MODEL_NAVIER_STOKES, FLUID_MODEL_NONE };
enum FluidSolverType { FLUID_SOLVER_KRYLOV, FLUID_SOLVER_FFT };
enum FluidTimeScheme { FLUID_BACKWARD_EULER, FLUID_CRANK_NICOLSON };
// How hard FFTW searches for the fastest plans (FFTW_ESTIMATE, FFTW_MEASURE, FFTW_PATIENT).
enum FftPlanRigor { FFT_PLAN_ESTIMATE, FFT_PLAN_MEASURE, FFT_PLAN_PATIENT };
// The FFTW planner flag of a rigor.
unsigned FftPlannerFlag(FftPlanRigor rigor);

struct FluidParams {
  FluidModelType model = FLUID_MODEL_STOKES; // none: no grid, the rods' local drag alone
  PetscReal mu = 1e-6;                       // viscosity, g/(um s)
  PetscReal rho = 1e-12;                     // density, g/um^3
  FluidSolverType solver = FLUID_SOLVER_KRYLOV;
  FluidTimeScheme time_scheme = FLUID_BACKWARD_EULER;
  PetscBool advection = PETSC_FALSE; // Navier-Stokes only: explicit centred u.grad u
  PetscInt fft_threads = 1;          // threads per rank of the FFT path
  FftPlanRigor fft_rigor = FFT_PLAN_PATIENT;
  std::string fft_wisdom; // FFTW wisdom file, read before planning and written after
};

// Reads -fluid_model, -fluid_mu, -fluid_rho (both > 0), -fluid_solver, -fluid_time_scheme,
// -fluid_advection, -fft_threads (>= 1), -fft_plan_rigor, -fft_wisdom under `prefix` (may be null).
// `params` holds the defaults on input.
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

// The exact FFT solves of poisson_fft.cpp (FFTW directly, plans made once, by default with
// FFTW_PATIENT);
// shared by the solvers of one fluid model. Any number may be alive at once.
class FftTransform;

// The linear solvers of a fluid model: the two scalar solvers, and with -fluid_solver fft the
// transform that also applies the whole projected operator (FftSolveProjected).
struct FluidLinearSolvers {
  std::unique_ptr<PeriodicPoissonSolver> pressure; // -L,  prefix -pressure_
  std::unique_ptr<PeriodicPoissonSolver> velocity; // sigma I - L,  prefix -velocity_
  FftTransform *fft = nullptr;
};
PetscErrorCode FluidLinearSolversCreate(const Grid &grid, const FluidParams &params,
                                        PetscReal velocity_shift, FluidLinearSolvers &solvers);
PetscErrorCode FluidLinearSolversDestroy(FluidLinearSolvers &solvers);

// KSP on a DMDA with the layout of grid.cell; options under `prefix`. Defaults: CG, rtol 1e-8,
// hypre PFMG (geometric multigrid -pc_type mg: levels down to >= 4 cells, SVD coarse solve).
PetscErrorCode KrylovPoissonSolverCreate(const Grid &grid, const char *prefix, PetscReal sigma,
                                         std::unique_ptr<PeriodicPoissonSolver> &solver);
// FFTW's thread and MPI set-up, once per process (later calls do nothing), before any FFTW plan.
// Plans are never cleaned up globally: fftw_cleanup would invalidate every other solver's plans.
void FftwInitialize();
// The transforms read and write the Vecs' arrays directly; on several ranks they need the z-slab
// layout of GridCreate (an error names the grid otherwise). Uses params.fft_threads threads,
// params.fft_rigor and params.fft_wisdom (when not empty).
PetscErrorCode FftTransformCreate(const Grid &grid, const FluidParams &params, FftTransform *&fft);
PetscErrorCode FftTransformDestroy(FftTransform *&fft);
PetscErrorCode FftPoissonSolverCreate(FftTransform *fft, PetscReal sigma,
                                      std::unique_ptr<PeriodicPoissonSolver> &solver);
// Per component of a solve's input r, read off its spectrum: the sum over the grid, and
// N sum r^2 (Parseval: the sum of |R_k|^2 over all modes).
struct FftInputMoments {
  std::array<PetscReal, 3> sum{}, energy{};
};
// u = scale P (sigma I - L)^+ r for face fields r, u on grid.vec (sigma >= 0; for sigma = 0 the
// mean of r is dropped and u has mean zero). r and u may be the same Vec. With `moments`, also
// those of r (collective).
PetscErrorCode FftSolveProjected(FftTransform *fft, PetscReal sigma, PetscReal scale, Vec r, Vec u,
                                 FftInputMoments *moments = nullptr);

// Stokes solver. The Krylov path keeps the previous p and u components as the initial guesses
// of the next solve.
class StokesSolver {
public:
  PetscErrorCode Create(const Grid &grid, const FluidParams &params);
  // f, u on grid.vec (faces). Errors if |mean(f)| is not round-off relative to max|f|.
  PetscErrorCode Solve(Vec f, Vec u);
  // The pressure p (on grid.cell, mean zero) of the force f: p = L^+ D f.
  PetscErrorCode Pressure(Vec f, Vec p);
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
