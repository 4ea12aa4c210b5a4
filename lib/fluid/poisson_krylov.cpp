// Krylov solver of the shifted periodic Poisson problem on the cell grid (DESIGN.md section 3):
//
//   (sigma I - L) x = b,   ((sigma I - L) x)_ijk = sigma x_ijk + (6 x_ijk - sum_nb x_nb) / h^2,
//
// with the 7-point periodic Laplacian L. -L is symmetric positive semidefinite with the
// constants as null space, so CG applies; for sigma = 0 the null space is attached to the
// operator and projected out of the right-hand side, and the solution is returned with mean 0.
//
// The operator is assembled by a KSPSetComputeOperators callback from the DMDA of the level it
// is asked for, with that level's h = L_box / N_level: geometric multigrid (-<prefix>pc_type mg)
// therefore rediscretizes on every coarse DMDA, or forms Galerkin products with
// -<prefix>pc_mg_galerkin. Every KSP/PC comes from the options under the solver's prefix.
// The assembled matrix is h^3 (sigma I - L) (finite-volume scaling; the right-hand side is
// scaled by h^3 too): with the DMDA's trilinear interpolation P and restriction P^T, the
// Galerkin product P^T A_h P is then close to the rediscretized A_2h. Unscaled finite
// differences make the coarse correction twice too large in 3D (44 instead of 11 CG iterations
// to 1e-12 at 32^3).
//
// Defaults (each applies only when the user gave no value for that option):
//   -ksp_type cg, -ksp_rtol 1e-8, previous solution as initial guess, -pc_type pfmg (hypre's
//   structured multigrid: 2.4x faster per IB step than PCMG at 64^3 with the same iterations);
//   with -pc_type mg, -pc_mg_levels such that the coarsest grid keeps >= 4 cells per direction.
//   Coarse solve of mg and gamg: -mg_coarse_pc_type svd. The coarse operator is singular when
//   sigma = 0; the default LU stops at the zero pivot of the constant mode, while the SVD
//   pseudo-inverse ignores that mode (PCSVD gathers the coarse matrix when run in parallel; the
//   coarse grid is 4^3, so this is cheap). A shifted LU (-mg_coarse_pc_factor_shift_type
//   nonzero) also works, the SVD was the more robust of the two in the tests.
//   PFMG needs a MATHYPRESTRUCT matrix: when -pc_type pfmg is given and -dm_mat_type is not, the
//   DMDA's matrix type is set to hyprestruct automatically.
#include "fluid/fluid.hpp"

#include <petscdmda.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace flagella {

namespace {

struct OperatorContext {
  std::array<PetscReal, 3> length{};
  PetscReal sigma = 0;
};

// Assembles h^3 (sigma I - L) on the DMDA of `ksp` (any multigrid level, h of that level).
PetscErrorCode ComputeShiftedMinusLaplacian(KSP ksp, Mat A, Mat B, void *ctx) {
  const auto *op = static_cast<const OperatorContext *>(ctx);
  DM dm;
  PetscInt M, N, P;
  std::array<PetscInt, 3> start, size;

  PetscFunctionBeginUser;
  PetscCall(KSPGetDM(ksp, &dm));
  PetscCall(DMDAGetInfo(dm, nullptr, &M, &N, &P, nullptr, nullptr, nullptr, nullptr, nullptr,
                        nullptr, nullptr, nullptr, nullptr));
  const PetscReal h = op->length[0] / M;
  PetscCheck(std::abs(op->length[1] / N - h) <= 1e-12 * h &&
                 std::abs(op->length[2] / P - h) <= 1e-12 * h,
             PetscObjectComm((PetscObject)ksp), PETSC_ERR_ARG_INCOMP,
             "Poisson level %" PetscInt_FMT " x %" PetscInt_FMT " x %" PetscInt_FMT
             " has unequal spacings",
             M, N, P);
  const PetscReal h3 = h * h * h, diag = h3 * op->sigma + 6 * h, off_diag = -h;
  PetscCall(DMDAGetCorners(dm, &start[0], &start[1], &start[2], &size[0], &size[1], &size[2]));
  PetscCall(ForBox(start, size, [&](PetscInt i, PetscInt j, PetscInt k) {
    MatStencil row{}, col[7]{};
    PetscScalar v[7];
    row.i = i, row.j = j, row.k = k;
    const PetscInt off[7][3] = {{0, 0, -1}, {0, -1, 0}, {-1, 0, 0}, {0, 0, 0},
                                {1, 0, 0},  {0, 1, 0},  {0, 0, 1}};
    for (int s = 0; s < 7; ++s) {
      col[s].i = i + off[s][0], col[s].j = j + off[s][1], col[s].k = k + off[s][2];
      v[s] = s == 3 ? diag : off_diag;
    }
    return MatSetValuesStencil(B, 1, &row, 7, col, v, INSERT_VALUES);
  }));
  PetscCall(MatAssemblyBegin(B, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(B, MAT_FINAL_ASSEMBLY));
  if (op->sigma == 0) {
    MatNullSpace constants;
    PetscCall(
        MatNullSpaceCreate(PetscObjectComm((PetscObject)B), PETSC_TRUE, 0, nullptr, &constants));
    PetscCall(MatSetNullSpace(B, constants));
    if (A != B) PetscCall(MatSetNullSpace(A, constants));
    PetscCall(MatNullSpaceDestroy(&constants));
  }
  PetscFunctionReturn(0);
}

// Inserts (key, value) for the prefix unless the user set it; remembers what it inserted.
class ScopedDefaults {
public:
  explicit ScopedDefaults(std::string prefix) : prefix_(std::move(prefix)) {}
  PetscErrorCode Set(const std::string &key, const std::string &value) {
    PetscBool given;
    const std::string name = "-" + prefix_ + key;
    PetscFunctionBeginUser;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &given));
    if (!given) {
      PetscCall(PetscOptionsSetValue(nullptr, name.c_str(), value.c_str()));
      inserted_.push_back(name);
    }
    PetscFunctionReturn(0);
  }
  PetscErrorCode Clear() {
    PetscFunctionBeginUser;
    for (const auto &name : inserted_) PetscCall(PetscOptionsClearValue(nullptr, name.c_str()));
    inserted_.clear();
    PetscFunctionReturn(0);
  }

private:
  std::string prefix_;
  std::vector<std::string> inserted_;
};

class KrylovPoissonSolver final : public PeriodicPoissonSolver {
public:
  PetscErrorCode Create(const Grid &grid, const char *prefix, PetscReal sigma);
  PetscErrorCode Solve(Vec b, Vec x) override;
  PetscErrorCode Destroy() override;
  PetscInt LastIterations() const override { return iterations_; }

private:
  OperatorContext op_;
  std::string prefix_;
  DM dm_ = nullptr;
  KSP ksp_ = nullptr;
  Vec rhs_ = nullptr;
  PetscReal h3_ = 1;
  PetscInt total_ = 0, iterations_ = 0;
};

// Levels such that every direction halves exactly down to a grid of >= 4 cells.
PetscInt DefaultMultigridLevels(const Grid &grid) {
  PetscInt levels = 1;
  std::array<PetscInt, 3> n = grid.n;
  while (n[0] % 2 == 0 && n[1] % 2 == 0 && n[2] % 2 == 0 && n[0] / 2 >= 4 && n[1] / 2 >= 4 &&
         n[2] / 2 >= 4) {
    for (auto &m : n) m /= 2;
    ++levels;
  }
  return levels;
}

PetscErrorCode KrylovPoissonSolver::Create(const Grid &grid, const char *prefix, PetscReal sigma) {
  PetscInt dof, sw, m[3];
  DMBoundaryType bx, by, bz;
  DMDAStencilType st;
  const PetscInt *lx, *ly, *lz;
  char pc_type[64] = "pfmg";
  PetscBool pc_given, mat_type_given;

  PetscFunctionBeginUser;
  PetscCheck(sigma >= 0, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "Poisson shift sigma must be >= 0, got %g", (double)sigma);
  op_.length = grid.length;
  op_.sigma = sigma;
  prefix_ = prefix;
  total_ = grid.total_cells();
  h3_ = grid.cell_volume();

  // A DMDA of its own, with the layout of grid.cell, so that the KSP's DM-attached callback and
  // matrix type do not leak into other solvers sharing grid.cell.
  PetscCall(DMDAGetInfo(grid.cell, nullptr, nullptr, nullptr, nullptr, &m[0], &m[1], &m[2], &dof,
                        &sw, &bx, &by, &bz, &st));
  PetscCall(DMDAGetOwnershipRanges(grid.cell, &lx, &ly, &lz));
  PetscCall(DMDACreate3d(grid.comm, bx, by, bz, DMDA_STENCIL_STAR, grid.n[0], grid.n[1], grid.n[2],
                         m[0], m[1], m[2], 1, 1, lx, ly, lz, &dm_));
  PetscCall(DMSetOptionsPrefix(dm_, prefix));
  PetscCall(DMSetFromOptions(dm_));
  PetscCall(DMSetUp(dm_));

  PetscCall(
      PetscOptionsGetString(nullptr, prefix, "-pc_type", pc_type, sizeof(pc_type), &pc_given));
  PetscCall(PetscOptionsHasName(nullptr, prefix, "-dm_mat_type", &mat_type_given));
  const std::string pc = pc_type;
  if (pc == "pfmg" && !mat_type_given) PetscCall(DMSetMatType(dm_, MATHYPRESTRUCT));

  PetscCall(KSPCreate(grid.comm, &ksp_));
  PetscCall(KSPSetOptionsPrefix(ksp_, prefix));
  PetscCall(KSPSetDM(ksp_, dm_));
  PetscCall(KSPSetComputeOperators(ksp_, ComputeShiftedMinusLaplacian, &op_));
  PetscCall(KSPSetType(ksp_, KSPCG));
  PetscCall(KSPSetTolerances(ksp_, 1e-8, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT));
  PetscCall(KSPSetInitialGuessNonzero(ksp_, PETSC_TRUE));

  ScopedDefaults defaults(prefix);
  PetscCall(defaults.Set("pc_type", "pfmg"));
  if (pc == "mg")
    PetscCall(defaults.Set("pc_mg_levels", std::to_string(DefaultMultigridLevels(grid))));
  if (pc == "mg" || pc == "gamg") PetscCall(defaults.Set("mg_coarse_pc_type", "svd"));
  PetscCall(KSPSetFromOptions(ksp_));
  PetscCall(KSPSetUp(ksp_));
  PetscCall(defaults.Clear());

  PetscCall(DMCreateGlobalVector(dm_, &rhs_));
  PetscFunctionReturn(0);
}

PetscErrorCode KrylovPoissonSolver::Solve(Vec b, Vec x) {
  KSPConvergedReason reason;
  PetscScalar sum;

  PetscFunctionBeginUser;
  PetscCall(VecAXPBY(rhs_, h3_, 0, b));
  if (op_.sigma == 0) {
    PetscCall(VecSum(rhs_, &sum));
    PetscCall(VecShift(rhs_, -sum / total_));
  }
  PetscCall(KSPSolve(ksp_, rhs_, x));
  PetscCall(KSPGetConvergedReason(ksp_, &reason));
  PetscCall(KSPGetIterationNumber(ksp_, &iterations_));
  PetscCheck(reason > 0, PetscObjectComm((PetscObject)ksp_), PETSC_ERR_NOT_CONVERGED,
             "Poisson solver -%s diverged: %s after %" PetscInt_FMT " iterations", prefix_.c_str(),
             KSPConvergedReasons[reason], iterations_);
  if (op_.sigma == 0) {
    PetscCall(VecSum(x, &sum));
    PetscCall(VecShift(x, -sum / total_));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode KrylovPoissonSolver::Destroy() {
  PetscFunctionBeginUser;
  PetscCall(VecDestroy(&rhs_));
  PetscCall(KSPDestroy(&ksp_));
  PetscCall(DMDestroy(&dm_));
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode KrylovPoissonSolverCreate(const Grid &grid, const char *prefix, PetscReal sigma,
                                         std::unique_ptr<PeriodicPoissonSolver> &solver) {
  PetscFunctionBeginUser;
  auto krylov = std::make_unique<KrylovPoissonSolver>();
  PetscCall(krylov->Create(grid, prefix, sigma));
  solver = std::move(krylov);
  PetscFunctionReturn(0);
}

} // namespace flagella
