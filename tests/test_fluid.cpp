// Tests of the periodic fluid solvers (lib/fluid.hpp, DESIGN.md section 3):
// - manufactured Stokes solution: second-order convergence of u and p (max norm), N = 16, 32, 64,
//   for the FFT solver and Krylov solvers with geometric multigrid and BoomerAMG;
// - FFT and every Krylov preconditioner agree on a pseudo-random mean-zero forcing, with D u at
//   round-off (FFT) or solver tolerance (Krylov); on several ranks the result matches a serial
//   FFT solve of the same forcing;
// - the FFT Stokes solution satisfies -mu L u + G p = f, D u = 0 to round-off, and the FFT
//   path's projected solve P (sigma I - L)^+ equals the composed scalar FFT solves
//   (projection after the component solves) to round-off, on a box of three different odd and
//   even sizes, in place, and with two FFTW threads;
// - errors: nonzero mean force, diverged Krylov solve;
// - Navier-Stokes: a decaying shear mode against its exact discrete decay rate (order 1 in dt for
//   backward Euler, 2 for Crank-Nicolson), and the advection term's second-order accuracy.
#include "fluid/fluid.hpp"

#include <gtest/gtest.h>

#include <fftw3.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

using namespace flagella;

namespace {

// A PETSc or flagella call that must succeed: ASSERT where the function may return early,
// EXPECT in functions that return a value.
#define PETSC_OK(call) ASSERT_EQ((call), 0)
#define PETSC_EXPECT_OK(call) EXPECT_EQ((call), 0)

const PetscReal two_pi = 2 * PETSC_PI;

// Options set for the lifetime of the object, e.g. "-pressure_pc_type hypre -velocity_x 1".
class ScopedOptions {
public:
  explicit ScopedOptions(const std::string &options) {
    std::istringstream in(options);
    std::vector<std::string> tokens;
    for (std::string t; in >> t;) tokens.push_back(t);
    const auto is_name = [](const std::string &t) {
      return t.size() > 1 && t[0] == '-' && std::isalpha(static_cast<unsigned char>(t[1]));
    };
    for (size_t i = 0; i < tokens.size(); ++i) {
      const std::string name = tokens[i];
      std::string value;
      if (i + 1 < tokens.size() && !is_name(tokens[i + 1])) value = tokens[++i];
      PETSC_EXPECT_OK(
          PetscOptionsSetValue(nullptr, name.c_str(), value.empty() ? nullptr : value.c_str()));
      names_.push_back(name);
    }
  }
  ~ScopedOptions() {
    for (const auto &n : names_) PETSC_EXPECT_OK(PetscOptionsClearValue(nullptr, n.c_str()));
  }

private:
  std::vector<std::string> names_;
};

struct TestGrid {
  Grid grid;
  explicit TestGrid(PetscInt n, MPI_Comm comm = PETSC_COMM_WORLD) {
    PETSC_EXPECT_OK(GridCreate(comm, {n, n, n}, {1, 1, 1}, grid));
  }
  // A box of n[d] cells of spacing h per direction.
  TestGrid(std::array<PetscInt, 3> n, PetscReal h) {
    PETSC_EXPECT_OK(GridCreate(PETSC_COMM_WORLD, n, {n[0] * h, n[1] * h, n[2] * h}, grid));
  }
  ~TestGrid() { PETSC_EXPECT_OK(GridDestroy(grid)); }
};

// Manufactured divergence-free velocity (each component independent of its own coordinate) and
// pressure on the unit box, with the Laplacian of u and the gradient of p.
PetscReal ExactU(int c, const std::array<PetscReal, 3> &x) {
  switch (c) {
  case 0:
    return std::sin(two_pi * x[1] + 1) * std::cos(two_pi * x[2]);
  case 1:
    return std::cos(two_pi * x[0]) * std::sin(2 * two_pi * x[2] + 0.3);
  default:
    return std::sin(two_pi * x[0] + 0.5) * std::sin(two_pi * x[1]);
  }
}
PetscReal ExactLaplacianU(int c, const std::array<PetscReal, 3> &x) {
  const PetscReal k2 = two_pi * two_pi;
  return -(c == 1 ? 5 * k2 : 2 * k2) * ExactU(c, x);
}
PetscReal ExactP(const std::array<PetscReal, 3> &x) {
  return std::sin(two_pi * x[0] + 0.2) * std::cos(2 * two_pi * x[1]) + std::cos(two_pi * x[2]);
}
PetscReal ExactGradP(int c, const std::array<PetscReal, 3> &x) {
  switch (c) {
  case 0:
    return two_pi * std::cos(two_pi * x[0] + 0.2) * std::cos(2 * two_pi * x[1]);
  case 1:
    return -2 * two_pi * std::sin(two_pi * x[0] + 0.2) * std::sin(2 * two_pi * x[1]);
  default:
    return -two_pi * std::sin(two_pi * x[2]);
  }
}
// (u.grad u)_c of the manufactured velocity.
PetscReal ExactAdvection(int c, const std::array<PetscReal, 3> &x) {
  const PetscReal ux = ExactU(0, x), uy = ExactU(1, x), uz = ExactU(2, x);
  const PetscReal X = two_pi * x[0], Y = two_pi * x[1], Z = two_pi * x[2];
  switch (c) {
  case 0:
    return uy * two_pi * std::cos(Y + 1) * std::cos(Z) -
           uz * two_pi * std::sin(Y + 1) * std::sin(Z);
  case 1:
    return -ux * two_pi * std::sin(X) * std::sin(2 * Z + 0.3) +
           uz * 2 * two_pi * std::cos(X) * std::cos(2 * Z + 0.3);
  default:
    return ux * two_pi * std::cos(X + 0.5) * std::sin(Y) +
           uy * two_pi * std::sin(X + 0.5) * std::cos(Y);
  }
}

// Fills a face (dof 3) or cell (dof 1) Vec with value(c, x) at the grid points.
template <class F> PetscErrorCode FillFaces(const Grid &g, Vec v, F value) {
  PetscScalar ****a;
  PetscFunctionBeginUser;
  PetscCall(DMDAVecGetArrayDOF(g.vec, v, &a));
  PetscCall(ForOwned(g, [&](PetscInt i, PetscInt j, PetscInt k) {
    for (int c = 0; c < 3; ++c)
      a[k][j][i][c] = value(c, i, j, k, GridPoint(g, Staggering::Face, c, i, j, k));
  }));
  PetscCall(DMDAVecRestoreArrayDOF(g.vec, v, &a));
  PetscFunctionReturn(0);
}
template <class F> PetscErrorCode FillCells(const Grid &g, Vec v, F value) {
  PetscScalar ***a;
  PetscFunctionBeginUser;
  PetscCall(DMDAVecGetArray(g.cell, v, &a));
  PetscCall(ForOwned(g, [&](PetscInt i, PetscInt j, PetscInt k) {
    a[k][j][i] = value(GridPoint(g, Staggering::Cell, 0, i, j, k));
  }));
  PetscCall(DMDAVecRestoreArray(g.cell, v, &a));
  PetscFunctionReturn(0);
}

// Removes the mean of each component of a face field.
// Layout-independent pseudo-random number in [-1, 1) from a global index (splitmix64).
PetscReal HashUniform(std::uint64_t key) {
  std::uint64_t z = key + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return 2.0 * (z >> 11) * (1.0 / 9007199254740992.0) - 1;
}
PetscErrorCode FillRandomForce(const Grid &g, Vec f) {
  PetscFunctionBeginUser;
  PetscCall(FillFaces(g, f, [&](int c, PetscInt i, PetscInt j, PetscInt k, auto) {
    return HashUniform(static_cast<std::uint64_t>(((k * g.n[1] + j) * g.n[0] + i) * 3 + c));
  }));
  PetscCall(RemoveComponentMeans(g, f));
  PetscFunctionReturn(0);
}

struct StokesResult {
  PetscReal error_u = 0, error_p = 0;
};

// Solves the manufactured problem (mu = 0.5) and returns max-norm errors of u and p.
PetscErrorCode ManufacturedStokes(PetscInt n, FluidSolverType type, StokesResult &result) {
  TestGrid tg(n);
  const Grid &g = tg.grid;
  FluidParams params;
  params.mu = 0.5;
  params.solver = type;
  StokesSolver stokes;
  Vec f, u, p, ue, pe;
  PetscScalar sum;

  PetscFunctionBeginUser;
  PetscCall(DMCreateGlobalVector(g.vec, &f));
  PetscCall(VecDuplicate(f, &u));
  PetscCall(VecDuplicate(f, &ue));
  PetscCall(DMCreateGlobalVector(g.cell, &p));
  PetscCall(VecDuplicate(p, &pe));
  PetscCall(FillFaces(g, f, [&](int c, PetscInt, PetscInt, PetscInt, const auto &x) {
    return -params.mu * ExactLaplacianU(c, x) + ExactGradP(c, x);
  }));
  PetscCall(RemoveComponentMeans(g, f));
  PetscCall(FillFaces(
      g, ue, [](int c, PetscInt, PetscInt, PetscInt, const auto &x) { return ExactU(c, x); }));
  PetscCall(FillCells(g, pe, [](const auto &x) { return ExactP(x); }));
  PetscCall(VecSum(pe, &sum));
  PetscCall(VecShift(pe, -sum / g.total_cells()));

  PetscCall(stokes.Create(g, params));
  PetscCall(stokes.Solve(f, u));
  PetscCall(stokes.Pressure(f, p));
  PetscCall(VecAXPY(u, -1, ue));
  PetscCall(VecAXPY(p, -1, pe));
  PetscCall(VecNorm(u, NORM_INFINITY, &result.error_u));
  PetscCall(VecNorm(p, NORM_INFINITY, &result.error_p));
  PetscCall(stokes.Destroy());
  for (Vec *v : {&f, &u, &ue, &p, &pe}) PetscCall(VecDestroy(v));
  PetscFunctionReturn(0);
}

void ExpectSecondOrderStokes(FluidSolverType type) {
  std::vector<StokesResult> r;
  for (PetscInt n : {16, 32, 64}) {
    StokesResult res;
    PETSC_OK(ManufacturedStokes(n, type, res));
    PETSC_OK(PetscPrintf(PETSC_COMM_WORLD,
                         "  N = %3d  |u - u_exact|_max = %.4e  |p - p_exact|_max = %.4e\n", (int)n,
                         (double)res.error_u, (double)res.error_p));
    r.push_back(res);
  }
  for (size_t i = 1; i < r.size(); ++i) {
    const PetscReal order_u = std::log2(r[i - 1].error_u / r[i].error_u);
    const PetscReal order_p = std::log2(r[i - 1].error_p / r[i].error_p);
    PETSC_OK(PetscPrintf(PETSC_COMM_WORLD, "  observed order: u %.3f, p %.3f\n", (double)order_u,
                         (double)order_p));
    EXPECT_GE(order_u, 1.8);
    EXPECT_GE(order_p, 1.8);
  }
}

} // namespace

namespace {

// Residual of (sigma I - L) x = b relative to |b| for a pseudo-random b (mean removed if sigma =
// 0).
PetscErrorCode PoissonResidual(const Grid &g, FluidSolverType type, PetscReal sigma,
                               PetscReal &residual) {
  FluidParams params;
  params.solver = type;
  FluidLinearSolvers solvers;
  Vec b, x, r;
  PetscScalar sum;
  PetscReal nb;
  PetscFunctionBeginUser;
  PetscCall(FluidLinearSolversCreate(g, params, sigma, solvers));
  PetscCall(DMCreateGlobalVector(g.cell, &b));
  PetscCall(VecDuplicate(b, &x));
  PetscCall(VecDuplicate(b, &r));
  PetscCall(FillCells(g, b, [&](const auto &p) {
    const auto i = static_cast<std::uint64_t>(p[0] / g.h),
               j = static_cast<std::uint64_t>(p[1] / g.h),
               k = static_cast<std::uint64_t>(p[2] / g.h);
    return HashUniform((k * g.n[1] + j) * g.n[0] + i);
  }));
  if (sigma == 0) {
    PetscCall(VecSum(b, &sum));
    PetscCall(VecShift(b, -sum / g.total_cells()));
  }
  PetscCall(VecSet(x, 0));
  PetscCall(solvers.velocity->Solve(b, x));
  PetscCall(ApplyLaplacian(g, x, r));
  PetscCall(VecAXPY(r, 1, b));
  PetscCall(VecAXPY(r, -sigma, x));
  PetscCall(VecNorm(r, NORM_2, &residual));
  PetscCall(VecNorm(b, NORM_2, &nb));
  residual /= nb;
  PetscCall(FluidLinearSolversDestroy(solvers));
  for (Vec *v : {&b, &x, &r}) PetscCall(VecDestroy(v));
  PetscFunctionReturn(0);
}

} // namespace

TEST(PoissonSolvers, ResidualOfShiftedLaplacian) {
  TestGrid tg(16);
  ScopedOptions opts("-velocity_ksp_rtol 1e-12");
  for (PetscReal sigma : {0.0, 100.0}) {
    PetscReal rf, rk;
    PETSC_OK(PoissonResidual(tg.grid, FLUID_SOLVER_FFT, sigma, rf));
    PETSC_OK(PoissonResidual(tg.grid, FLUID_SOLVER_KRYLOV, sigma, rk));
    PETSC_OK(PetscPrintf(PETSC_COMM_WORLD, "  sigma %g: residual fft %.2e, krylov %.2e\n",
                         (double)sigma, (double)rf, (double)rk));
    EXPECT_LE(rf, 1e-13);
    EXPECT_LE(rk, 1e-10);
  }
}

TEST(StokesConvergence, Fft) {
  ExpectSecondOrderStokes(FLUID_SOLVER_FFT);
}

TEST(StokesConvergence, KrylovGeometricMultigrid) {
  ScopedOptions opts("-pressure_ksp_rtol 1e-10 -velocity_ksp_rtol 1e-10 -pressure_pc_type mg "
                     "-velocity_pc_type mg");
  ExpectSecondOrderStokes(FLUID_SOLVER_KRYLOV);
}

TEST(StokesConvergence, KrylovBoomerAMG) {
  ScopedOptions opts("-pressure_ksp_rtol 1e-10 -velocity_ksp_rtol 1e-10 -pressure_pc_type hypre "
                     "-pressure_pc_hypre_type boomeramg -velocity_pc_type hypre "
                     "-velocity_pc_hypre_type boomeramg");
  ExpectSecondOrderStokes(FLUID_SOLVER_KRYLOV);
}

namespace {

struct Solution {
  Vec u = nullptr, p = nullptr;
};

PetscErrorCode SolveRandom(const Grid &g, FluidSolverType type, Vec f, Solution &s,
                           std::array<PetscInt, 4> *its = nullptr) {
  FluidParams params;
  params.mu = 1e-6;
  params.solver = type;
  StokesSolver stokes;
  PetscFunctionBeginUser;
  PetscCall(DMCreateGlobalVector(g.vec, &s.u));
  PetscCall(DMCreateGlobalVector(g.cell, &s.p));
  PetscCall(stokes.Create(g, params));
  PetscCall(stokes.Solve(f, s.u));
  PetscCall(stokes.Pressure(f, s.p));
  if (its) *its = stokes.LastIterations();
  PetscCall(stokes.Destroy());
  PetscFunctionReturn(0);
}

PetscReal RelativeDifference(Vec a, Vec b) {
  Vec d;
  PetscReal nd, nb;
  PETSC_EXPECT_OK(VecDuplicate(a, &d));
  PETSC_EXPECT_OK(VecWAXPY(d, -1, a, b));
  PETSC_EXPECT_OK(VecNorm(d, NORM_2, &nd));
  PETSC_EXPECT_OK(VecNorm(b, NORM_2, &nb));
  PETSC_EXPECT_OK(VecDestroy(&d));
  return nd / nb;
}

// max|D u| * h / max|u|: the divergence relative to the velocity differences it is made of.
PetscReal RelativeDivergence(const Grid &g, Vec u) {
  Vec du;
  PetscReal nd, nu;
  PETSC_EXPECT_OK(DMCreateGlobalVector(g.cell, &du));
  PETSC_EXPECT_OK(ApplyDivergence(g, u, du));
  PETSC_EXPECT_OK(VecNorm(du, NORM_INFINITY, &nd));
  PETSC_EXPECT_OK(VecNorm(u, NORM_INFINITY, &nu));
  PETSC_EXPECT_OK(VecDestroy(&du));
  return nd * g.h / nu;
}

} // namespace

TEST(StokesAgreement, FftAndEveryPreconditioner) {
  TestGrid tg(32);
  const Grid &g = tg.grid;
  Vec f;
  PETSC_OK(DMCreateGlobalVector(g.vec, &f));
  PETSC_OK(FillRandomForce(g, f));
  Solution ref;
  PETSC_OK(SolveRandom(g, FLUID_SOLVER_FFT, f, ref));
  const PetscReal div_fft = RelativeDivergence(g, ref.u);
  PETSC_OK(PetscPrintf(PETSC_COMM_WORLD, "  fft: max|D u| h / max|u| = %.2e\n", (double)div_fft));
  EXPECT_LE(div_fft, 1e-12);

  const std::string tight = "-pressure_ksp_rtol 1e-11 -velocity_ksp_rtol 1e-11 ";
  const std::vector<std::pair<std::string, std::string>> configs = {
      {"default (pfmg)", ""},
      {"mg (default levels)", "-pressure_pc_type mg -velocity_pc_type mg"},
      {"mg 3 levels", "-pressure_pc_type mg -pressure_pc_mg_levels 3 -velocity_pc_type mg "
                      "-velocity_pc_mg_levels 3"},
      {"mg galerkin", "-pressure_pc_type mg -pressure_pc_mg_galerkin -velocity_pc_type mg "
                      "-velocity_pc_mg_galerkin"},
      {"boomeramg", "-pressure_pc_type hypre -pressure_pc_hypre_type boomeramg "
                    "-velocity_pc_type hypre -velocity_pc_hypre_type boomeramg"},
      {"pfmg", "-pressure_pc_type pfmg -velocity_pc_type pfmg"},
      {"gamg", "-pressure_pc_type gamg -velocity_pc_type gamg"},
  };
  for (const auto &[name, options] : configs) {
    SCOPED_TRACE(name);
    ScopedOptions opts(tight + options);
    Solution s;
    std::array<PetscInt, 4> its{};
    PETSC_OK(SolveRandom(g, FLUID_SOLVER_KRYLOV, f, s, &its));
    const PetscReal du = RelativeDifference(s.u, ref.u), dp = RelativeDifference(s.p, ref.p);
    const PetscReal div = RelativeDivergence(g, s.u);
    PETSC_OK(PetscPrintf(PETSC_COMM_WORLD,
                         "  %-14s |u - u_fft|/|u_fft| = %.2e  |p - p_fft|/|p_fft| = %.2e  "
                         "max|D u| h/max|u| = %.2e  its p %d, u %d %d %d\n",
                         name.c_str(), (double)du, (double)dp, (double)div, (int)its[0],
                         (int)its[1], (int)its[2], (int)its[3]));
    EXPECT_LE(du, 1e-8);
    EXPECT_LE(dp, 1e-8);
    EXPECT_LE(div, 1e-9);
    PETSC_OK(VecDestroy(&s.u));
    PETSC_OK(VecDestroy(&s.p));
  }
  PETSC_OK(VecDestroy(&ref.u));
  PETSC_OK(VecDestroy(&ref.p));
  PETSC_OK(VecDestroy(&f));
}

// On P ranks, the parallel FFT and multigrid results equal a serial FFT solve of the same
// forcing on each rank (compared by norms and by the inner product with a fixed weight).
TEST(StokesAgreement, ParallelMatchesSerial) {
  auto summary = [](const Grid &g, FluidSolverType type, std::array<PetscReal, 4> &out) {
    Vec f, w;
    Solution s;
    PetscFunctionBeginUser;
    PetscCall(DMCreateGlobalVector(g.vec, &f));
    PetscCall(VecDuplicate(f, &w));
    PetscCall(FillRandomForce(g, f));
    PetscCall(FillFaces(
        g, w, [](int c, PetscInt, PetscInt, PetscInt, const auto &x) { return ExactU(c, x); }));
    PetscCall(SolveRandom(g, type, f, s));
    PetscScalar dot;
    PetscCall(VecDot(s.u, w, &dot));
    out[0] = dot;
    PetscCall(VecNorm(s.u, NORM_2, &out[1]));
    PetscCall(VecNorm(s.u, NORM_INFINITY, &out[2]));
    PetscCall(VecNorm(s.p, NORM_2, &out[3]));
    for (Vec *v : {&f, &w, &s.u, &s.p}) PetscCall(VecDestroy(v));
    PetscFunctionReturn(0);
  };
  std::array<PetscReal, 4> serial{}, fft{}, mg{};
  {
    TestGrid tg(16, PETSC_COMM_SELF);
    PETSC_OK(summary(tg.grid, FLUID_SOLVER_FFT, serial));
  }
  TestGrid tg(16);
  PETSC_OK(summary(tg.grid, FLUID_SOLVER_FFT, fft));
  {
    ScopedOptions opts("-pressure_ksp_rtol 1e-12 -velocity_ksp_rtol 1e-12");
    PETSC_OK(summary(tg.grid, FLUID_SOLVER_KRYLOV, mg));
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(fft[i], serial[i], 1e-12 * std::abs(serial[i])) << "quantity " << i;
    EXPECT_NEAR(mg[i], serial[i], 1e-8 * std::abs(serial[i])) << "quantity " << i;
  }
}

// The projected FFT solve against the same operator composed of scalar FFT solves: u* = (sigma I -
// L)^+ r per component, phi = L^+ D u*, u = scale (u* - G phi). Box 12 x 9 x 10, so that every
// direction has its own symbols (and odd and even sizes, uneven slabs on two ranks).
TEST(StokesAgreement, FftProjectedMatchesComposedScalarSolves) {
  TestGrid tg({12, 9, 10}, 0.1);
  const Grid &g = tg.grid;
  Vec r, u, ref, gphi, comp, ustar, phi, div;
  PETSC_OK(DMCreateGlobalVector(g.vec, &r));
  for (Vec *v : {&u, &ref, &gphi}) PETSC_OK(VecDuplicate(r, v));
  PETSC_OK(DMCreateGlobalVector(g.cell, &comp));
  for (Vec *v : {&ustar, &phi, &div}) PETSC_OK(VecDuplicate(comp, v));
  PETSC_OK(FillRandomForce(g, r));
  PETSC_OK(VecShift(r, 0.25)); // a mean, which sigma > 0 keeps and sigma = 0 drops
  const PetscReal scale = 3.5;
  for (PetscReal sigma : {0.0, 400.0}) {
    SCOPED_TRACE(sigma);
    FluidParams params;
    params.solver = FLUID_SOLVER_FFT;
    FluidLinearSolvers solvers;
    PETSC_OK(FluidLinearSolversCreate(g, params, sigma, solvers));
    for (int c = 0; c < 3; ++c) {
      PETSC_OK(VecStrideGather(r, c, comp, INSERT_VALUES));
      PETSC_OK(solvers.velocity->Solve(comp, ustar));
      PETSC_OK(VecStrideScatter(ustar, c, ref, INSERT_VALUES));
    }
    PETSC_OK(ApplyDivergence(g, ref, div));
    PETSC_OK(VecScale(div, -1));
    PETSC_OK(solvers.pressure->Solve(div, phi));
    PETSC_OK(ApplyGradient(g, phi, gphi));
    PETSC_OK(VecAXPY(ref, -1, gphi));
    PETSC_OK(VecScale(ref, scale));

    PETSC_OK(FftSolveProjected(solvers.fft, sigma, scale, r, u));
    const PetscReal d = RelativeDifference(u, ref), div_u = RelativeDivergence(g, u);
    PETSC_OK(VecCopy(r, gphi));
    PETSC_OK(FftSolveProjected(solvers.fft, sigma, scale, gphi, gphi));
    const PetscReal d_in_place = RelativeDifference(gphi, ref);
    PETSC_OK(FluidLinearSolversDestroy(solvers));
    params.fft_threads = 2;
    PETSC_OK(FluidLinearSolversCreate(g, params, sigma, solvers));
    PETSC_OK(FftSolveProjected(solvers.fft, sigma, scale, r, gphi));
    const PetscReal d_threads = RelativeDifference(gphi, ref);
    PETSC_OK(FluidLinearSolversDestroy(solvers));
    PETSC_OK(PetscPrintf(
        PETSC_COMM_WORLD,
        "  sigma %g: |u - u_composed|/|u_composed| = %.2e (in place %.2e, 2 threads "
        "%.2e), max|D u| h / max|u| = %.2e\n",
        (double)sigma, (double)d, (double)d_in_place, (double)d_threads, (double)div_u));
    EXPECT_LE(d, 1e-13);
    EXPECT_LE(d_in_place, 1e-13);
    EXPECT_LE(d_threads, 1e-13);
    EXPECT_LE(div_u, 1e-13);
  }
  for (Vec *v : {&r, &u, &ref, &gphi, &comp, &ustar, &phi, &div}) PETSC_OK(VecDestroy(v));
}

// The FFT Stokes solution satisfies the discrete equations to round-off on a box of three
// different sizes: -mu L u + G p = f and D u = 0, with p from StokesSolver::Pressure.
TEST(StokesAgreement, FftResidualIsRoundOff) {
  TestGrid tg({12, 9, 10}, 0.1);
  const Grid &g = tg.grid;
  FluidParams params;
  params.mu = 1e-6;
  params.solver = FLUID_SOLVER_FFT;
  StokesSolver stokes;
  Vec f, u, r, gp, p;
  PetscReal nr, nf;
  PETSC_OK(DMCreateGlobalVector(g.vec, &f));
  for (Vec *v : {&u, &r, &gp}) PETSC_OK(VecDuplicate(f, v));
  PETSC_OK(DMCreateGlobalVector(g.cell, &p));
  PETSC_OK(FillRandomForce(g, f));
  PETSC_OK(stokes.Create(g, params));
  PETSC_OK(stokes.Solve(f, u));
  PETSC_OK(stokes.Pressure(f, p));
  PETSC_OK(ApplyVectorLaplacian(g, u, r));
  PETSC_OK(VecScale(r, -params.mu));
  PETSC_OK(ApplyGradient(g, p, gp));
  PETSC_OK(VecAXPY(r, 1, gp));
  PETSC_OK(VecAXPY(r, -1, f));
  PETSC_OK(VecNorm(r, NORM_2, &nr));
  PETSC_OK(VecNorm(f, NORM_2, &nf));
  const PetscReal div = RelativeDivergence(g, u);
  PETSC_OK(PetscPrintf(PETSC_COMM_WORLD,
                       "  |-mu L u + G p - f|/|f| = %.2e, max|D u| h / max|u| = %.2e\n",
                       (double)(nr / nf), (double)div));
  EXPECT_LE(nr / nf, 1e-13);
  EXPECT_LE(div, 1e-13);
  PETSC_OK(stokes.Destroy());
  for (Vec *v : {&f, &u, &r, &gp, &p}) PETSC_OK(VecDestroy(v));
}

TEST(StokesErrors, NonzeroMeanForce) {
  TestGrid tg(8);
  const Grid &g = tg.grid;
  FluidParams params;
  params.solver = FLUID_SOLVER_FFT;
  StokesSolver stokes;
  Vec f, u, p;
  PETSC_OK(DMCreateGlobalVector(g.vec, &f));
  PETSC_OK(VecDuplicate(f, &u));
  PETSC_OK(DMCreateGlobalVector(g.cell, &p));
  PETSC_OK(FillRandomForce(g, f));
  PETSC_OK(stokes.Create(g, params));
  PETSC_OK(stokes.Solve(f, u));
  PETSC_OK(VecShift(f, 1e-3));
  PETSC_OK(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  const PetscErrorCode ierr = stokes.Solve(f, u);
  PETSC_OK(PetscPopErrorHandler());
  EXPECT_EQ(ierr, PETSC_ERR_ARG_WRONG);
  PETSC_OK(stokes.Destroy());
  for (Vec *v : {&f, &u, &p}) PETSC_OK(VecDestroy(v));
}

TEST(StokesErrors, DivergedKrylovSolveIsAnError) {
  TestGrid tg(16);
  const Grid &g = tg.grid;
  ScopedOptions opts("-pressure_ksp_rtol 1e-14 -pressure_ksp_max_it 1 -pressure_pc_type jacobi");
  FluidParams params;
  StokesSolver stokes;
  Vec f, u, p;
  PETSC_OK(DMCreateGlobalVector(g.vec, &f));
  PETSC_OK(VecDuplicate(f, &u));
  PETSC_OK(DMCreateGlobalVector(g.cell, &p));
  PETSC_OK(FillRandomForce(g, f));
  PETSC_OK(stokes.Create(g, params));
  PETSC_OK(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  const PetscErrorCode ierr = stokes.Solve(f, u);
  PETSC_OK(PetscPopErrorHandler());
  EXPECT_EQ(ierr, PETSC_ERR_NOT_CONVERGED);
  PETSC_OK(stokes.Destroy());
  for (Vec *v : {&f, &u, &p}) PETSC_OK(VecDestroy(v));
}

// -fft_wisdom: the first solver writes the file; with the process's wisdom forgotten, a second
// one reads it and plans the same transforms, so the two solutions agree bit for bit.
TEST(FluidParams, FftWisdomFileGivesIdenticalPlans) {
  TestGrid tg(16);
  const Grid &g = tg.grid;
  char dir[] = "/tmp/flagella_wisdom_XXXXXX";
  int made = 1;
  PetscMPIInt rank;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  if (rank == 0) made = mkdtemp(dir) != nullptr;
  MPI_Bcast(&made, 1, MPI_INT, 0, PETSC_COMM_WORLD);
  MPI_Bcast(dir, sizeof(dir), MPI_CHAR, 0, PETSC_COMM_WORLD);
  ASSERT_TRUE(made);
  FluidParams params;
  params.mu = 1e-6;
  params.solver = FLUID_SOLVER_FFT;
  params.fft_wisdom = std::string(dir) + "/wisdom";
  Vec f, u[2];
  PETSC_OK(DMCreateGlobalVector(g.vec, &f));
  PETSC_OK(FillRandomForce(g, f));
  for (Vec &v : u) {
    StokesSolver stokes;
    PETSC_OK(VecDuplicate(f, &v));
    PETSC_OK(stokes.Create(g, params));
    PETSC_OK(stokes.Solve(f, v));
    PETSC_OK(stokes.Destroy());
    PetscBool exists;
    PETSC_OK(PetscTestFile(params.fft_wisdom.c_str(), 'r', &exists));
    EXPECT_TRUE(exists);
    fftw_forget_wisdom();
  }
  PetscReal d;
  PETSC_OK(VecAXPY(u[1], -1, u[0]));
  PETSC_OK(VecNorm(u[1], NORM_INFINITY, &d));
  EXPECT_EQ(d, 0);
  for (Vec *v : {&f, &u[0], &u[1]}) PETSC_OK(VecDestroy(v));
  MPI_Barrier(PETSC_COMM_WORLD);
  if (rank == 0) {
    std::remove(params.fft_wisdom.c_str());
    rmdir(dir);
  }
}

TEST(FluidParams, RejectsNonPositiveViscosity) {
  ScopedOptions opts("-fluid_mu -1");
  FluidParams params;
  PETSC_OK(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  const PetscErrorCode ierr = FluidParamsFromOptions(PETSC_COMM_WORLD, nullptr, params);
  PETSC_OK(PetscPopErrorHandler());
  EXPECT_EQ(ierr, PETSC_ERR_ARG_OUTOFRANGE);
}

TEST(FluidParams, ReadsSolverAndScheme) {
  ScopedOptions opts("-fluid_solver fft -fluid_time_scheme crank_nicolson -fluid_advection");
  FluidParams params;
  PETSC_OK(FluidParamsFromOptions(PETSC_COMM_WORLD, nullptr, params));
  EXPECT_EQ(params.solver, FLUID_SOLVER_FFT);
  EXPECT_EQ(params.time_scheme, FLUID_CRANK_NICOLSON);
  EXPECT_TRUE(params.advection);
}

namespace {

// Shear mode u_x = sin(2 pi y) on the unit box (mu = rho = 1), run to T = 0.05; returns the max
// error against u(T) = u(0) exp(lambda_h T), lambda_h = -4 sin^2(pi h)/h^2, the discrete
// Laplacian's eigenvalue, so that the error is purely temporal.
PetscErrorCode ShearDecayError(const Grid &g, FluidParams params, PetscInt steps,
                               PetscReal &error) {
  const PetscReal T = 0.05, dt = T / steps;
  const PetscReal s = std::sin(PETSC_PI * g.h);
  const PetscReal lambda = -4 * s * s / (g.h * g.h);
  NavierStokes ns;
  Vec f, exact;
  PetscFunctionBeginUser;
  params.mu = params.rho = 1;
  PetscCall(ns.Create(g, params, dt));
  PetscCall(DMCreateGlobalVector(g.vec, &f));
  PetscCall(VecDuplicate(f, &exact));
  PetscCall(VecSet(f, 0));
  PetscCall(FillFaces(g, ns.Velocity(), [](int c, PetscInt, PetscInt, PetscInt, const auto &x) {
    return c == 0 ? std::sin(two_pi * x[1]) : 0.0;
  }));
  for (PetscInt n = 0; n < steps; ++n) PetscCall(ns.Step(f));
  PetscCall(FillFaces(g, exact, [&](int c, PetscInt, PetscInt, PetscInt, const auto &x) {
    return c == 0 ? std::sin(two_pi * x[1]) * std::exp(lambda * T) : 0.0;
  }));
  PetscCall(VecAXPY(exact, -1, ns.Velocity()));
  PetscCall(VecNorm(exact, NORM_INFINITY, &error));
  PetscCall(ns.Destroy());
  PetscCall(VecDestroy(&f));
  PetscCall(VecDestroy(&exact));
  PetscFunctionReturn(0);
}

void ExpectTemporalOrder(FluidSolverType solver, FluidTimeScheme scheme, PetscBool advection,
                         PetscReal min_order, PetscReal max_order) {
  TestGrid tg(16);
  FluidParams params;
  params.solver = solver;
  params.time_scheme = scheme;
  params.advection = advection;
  std::vector<PetscReal> e;
  for (PetscInt steps : {10, 20, 40}) {
    PetscReal err;
    PETSC_OK(ShearDecayError(tg.grid, params, steps, err));
    PETSC_OK(PetscPrintf(PETSC_COMM_WORLD, "  steps %3d  error %.4e\n", (int)steps, (double)err));
    e.push_back(err);
  }
  for (size_t i = 1; i < e.size(); ++i) {
    const PetscReal order = std::log2(e[i - 1] / e[i]);
    PETSC_OK(PetscPrintf(PETSC_COMM_WORLD, "  observed order in dt: %.3f\n", (double)order));
    EXPECT_GE(order, min_order);
    EXPECT_LE(order, max_order);
  }
}

} // namespace

TEST(NavierStokesShearDecay, BackwardEulerFft) {
  ExpectTemporalOrder(FLUID_SOLVER_FFT, FLUID_BACKWARD_EULER, PETSC_FALSE, 0.9, 1.2);
}
TEST(NavierStokesShearDecay, CrankNicolsonFft) {
  ExpectTemporalOrder(FLUID_SOLVER_FFT, FLUID_CRANK_NICOLSON, PETSC_FALSE, 1.9, 2.2);
}
TEST(NavierStokesShearDecay, BackwardEulerKrylov) {
  ScopedOptions opts("-pressure_ksp_rtol 1e-12 -velocity_ksp_rtol 1e-12");
  ExpectTemporalOrder(FLUID_SOLVER_KRYLOV, FLUID_BACKWARD_EULER, PETSC_FALSE, 0.9, 1.2);
}
TEST(NavierStokesShearDecay, CrankNicolsonKrylov) {
  ScopedOptions opts("-pressure_ksp_rtol 1e-12 -velocity_ksp_rtol 1e-12");
  ExpectTemporalOrder(FLUID_SOLVER_KRYLOV, FLUID_CRANK_NICOLSON, PETSC_FALSE, 1.9, 2.2);
}
// u.grad u vanishes for the shear mode, also discretely: advection must not change the decay.
TEST(NavierStokesShearDecay, CrankNicolsonWithAdvection) {
  ExpectTemporalOrder(FLUID_SOLVER_FFT, FLUID_CRANK_NICOLSON, PETSC_TRUE, 1.9, 2.2);
}

TEST(Advection, SecondOrderOnSmoothField) {
  std::vector<PetscReal> e;
  for (PetscInt n : {16, 32, 64}) {
    TestGrid tg(n);
    const Grid &g = tg.grid;
    Advection adv;
    Vec u, a, exact;
    PETSC_OK(DMCreateGlobalVector(g.vec, &u));
    PETSC_OK(VecDuplicate(u, &a));
    PETSC_OK(VecDuplicate(u, &exact));
    PETSC_OK(FillFaces(
        g, u, [](int c, PetscInt, PetscInt, PetscInt, const auto &x) { return ExactU(c, x); }));
    PETSC_OK(FillFaces(g, exact, [](int c, PetscInt, PetscInt, PetscInt, const auto &x) {
      return ExactAdvection(c, x);
    }));
    PETSC_OK(adv.Create(g));
    PETSC_OK(adv.Apply(u, a));
    PETSC_OK(VecAXPY(a, -1, exact));
    PetscReal err;
    PETSC_OK(VecNorm(a, NORM_INFINITY, &err));
    PETSC_OK(PetscPrintf(PETSC_COMM_WORLD, "  N = %3d  |A_h(u) - u.grad u|_max = %.4e\n", (int)n,
                         (double)err));
    e.push_back(err);
    PETSC_OK(adv.Destroy());
    for (Vec *v : {&u, &a, &exact}) PETSC_OK(VecDestroy(v));
  }
  for (size_t i = 1; i < e.size(); ++i) EXPECT_GE(std::log2(e[i - 1] / e[i]), 1.8);
}
