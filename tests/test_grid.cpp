// Discrete identities of the periodic MAC operators (to round-off, on random fields) and their
// second-order truncation error on smooth fields. Runs on any number of ranks.
#include "grid/grid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

using namespace flagella;

namespace {

// A PETSc or flagella call that must succeed: ASSERT where the function may return early,
// EXPECT in functions that return a value.
#define PETSC_OK(call) ASSERT_EQ((call), 0)
#define PETSC_EXPECT_OK(call) EXPECT_EQ((call), 0)

using Field = std::function<PetscReal(PetscReal, PetscReal, PetscReal)>;

struct GridFixture : ::testing::Test {
  Grid grid;
  PetscRandom rnd = nullptr;
  void SetUp() override {
    // Unequal counts with one spacing h = 0.25: the layout must not assume a cube.
    ASSERT_EQ(GridCreate(PETSC_COMM_WORLD, {8, 12, 16}, {2.0, 3.0, 4.0}, grid), 0);
    ASSERT_EQ(PetscRandomCreate(PETSC_COMM_WORLD, &rnd), 0);
    ASSERT_EQ(PetscRandomSetInterval(rnd, -1, 1), 0);
    ASSERT_EQ(PetscRandomSetFromOptions(rnd), 0);
  }
  void TearDown() override {
    PETSC_OK(PetscRandomDestroy(&rnd));
    PETSC_OK(GridDestroy(grid));
  }
  Vec Cells() {
    Vec v;
    PETSC_EXPECT_OK(DMCreateGlobalVector(grid.cell, &v));
    PETSC_EXPECT_OK(VecSetRandom(v, rnd));
    return v;
  }
  Vec Staggered() {
    Vec v;
    PETSC_EXPECT_OK(DMCreateGlobalVector(grid.vec, &v));
    PETSC_EXPECT_OK(VecSetRandom(v, rnd));
    return v;
  }
};

PetscReal Norm(Vec v) {
  PetscReal n;
  PETSC_EXPECT_OK(VecNorm(v, NORM_INFINITY, &n));
  return n;
}

// ||a - b||_inf / ||b||_inf
PetscReal RelDiff(Vec a, Vec b) {
  Vec d;
  PETSC_EXPECT_OK(VecDuplicate(a, &d));
  PETSC_EXPECT_OK(VecWAXPY(d, -1.0, b, a));
  PetscReal r = Norm(d) / Norm(b);
  PETSC_EXPECT_OK(VecDestroy(&d));
  return r;
}

PetscReal Dot(Vec a, Vec b) {
  PetscScalar s;
  PETSC_EXPECT_OK(VecDot(a, b, &s));
  return PetscRealPart(s);
}

TEST_F(GridFixture, DivGradIsLaplacian) {
  Vec p = Cells(), g = Staggered(), dg = Cells(), lp = Cells();
  PETSC_OK(ApplyGradient(grid, p, g));
  PETSC_OK(ApplyDivergence(grid, g, dg));
  PETSC_OK(ApplyLaplacian(grid, p, lp));
  EXPECT_LT(RelDiff(dg, lp), 1e-14);
  PETSC_OK(VecDestroy(&p));
  PETSC_OK(VecDestroy(&g));
  PETSC_OK(VecDestroy(&dg));
  PETSC_OK(VecDestroy(&lp));
}

TEST_F(GridFixture, DivOfCurlAndCurlOfGradVanish) {
  Vec n = Staggered(), c = Staggered(), dc = Cells(), p = Cells(), g = Staggered(),
      cg = Staggered();
  PETSC_OK(ApplyCurlEdgeToFace(grid, n, c));
  PETSC_OK(ApplyDivergence(grid, c, dc));
  EXPECT_LT(Norm(dc), 1e-14 * Norm(c) / grid.h);
  PETSC_OK(ApplyGradient(grid, p, g));
  PETSC_OK(ApplyCurlFaceToEdge(grid, g, cg));
  EXPECT_LT(Norm(cg), 1e-14 * Norm(g) / grid.h);
  EXPECT_GT(Norm(c), 1.0); // the fields themselves are not trivially zero
  PETSC_OK(VecDestroy(&n));
  PETSC_OK(VecDestroy(&c));
  PETSC_OK(VecDestroy(&dc));
  PETSC_OK(VecDestroy(&p));
  PETSC_OK(VecDestroy(&g));
  PETSC_OK(VecDestroy(&cg));
}

TEST_F(GridFixture, CurlsAreAdjoint) {
  Vec u = Staggered(), n = Staggered(), cu = Staggered(), cn = Staggered();
  PETSC_OK(ApplyCurlFaceToEdge(grid, u, cu));
  PETSC_OK(ApplyCurlEdgeToFace(grid, n, cn));
  const PetscReal lhs = Dot(cu, n), rhs = Dot(u, cn);
  EXPECT_NEAR(lhs, rhs, 1e-13 * std::sqrt(Dot(cu, cu) * Dot(n, n)));
  PETSC_OK(VecDestroy(&u));
  PETSC_OK(VecDestroy(&n));
  PETSC_OK(VecDestroy(&cu));
  PETSC_OK(VecDestroy(&cn));
}

TEST_F(GridFixture, GradientIsMinusDivergenceTransposed) {
  Vec p = Cells(), u = Staggered(), g = Staggered(), du = Cells();
  PETSC_OK(ApplyGradient(grid, p, g));
  PETSC_OK(ApplyDivergence(grid, u, du));
  EXPECT_NEAR(Dot(g, u), -Dot(p, du), 1e-13 * std::sqrt(Dot(g, g) * Dot(u, u)));
  PETSC_OK(VecDestroy(&p));
  PETSC_OK(VecDestroy(&u));
  PETSC_OK(VecDestroy(&g));
  PETSC_OK(VecDestroy(&du));
}

TEST_F(GridFixture, LaplacianCommutesWithGradientAndCurls) {
  Vec p = Cells(), lp = Cells(), glp = Staggered(), g = Staggered(), lg = Staggered();
  PETSC_OK(ApplyLaplacian(grid, p, lp));
  PETSC_OK(ApplyGradient(grid, lp, glp));
  PETSC_OK(ApplyGradient(grid, p, g));
  PETSC_OK(ApplyVectorLaplacian(grid, g, lg));
  EXPECT_LT(RelDiff(glp, lg), 1e-13);
  Vec u = Staggered(), lu = Staggered(), clu = Staggered(), cu = Staggered(), lcu = Staggered();
  PETSC_OK(ApplyVectorLaplacian(grid, u, lu));
  PETSC_OK(ApplyCurlFaceToEdge(grid, lu, clu));
  PETSC_OK(ApplyCurlFaceToEdge(grid, u, cu));
  PETSC_OK(ApplyVectorLaplacian(grid, cu, lcu));
  EXPECT_LT(RelDiff(clu, lcu), 1e-13);
  PETSC_OK(VecDestroy(&p));
  PETSC_OK(VecDestroy(&lp));
  PETSC_OK(VecDestroy(&glp));
  PETSC_OK(VecDestroy(&g));
  PETSC_OK(VecDestroy(&lg));
  PETSC_OK(VecDestroy(&u));
  PETSC_OK(VecDestroy(&lu));
  PETSC_OK(VecDestroy(&clu));
  PETSC_OK(VecDestroy(&cu));
  PETSC_OK(VecDestroy(&lcu));
}

TEST(GridOptions, RejectsUnequalSpacing) {
  Grid grid;
  PETSC_OK(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  PetscErrorCode ierr = GridCreate(PETSC_COMM_WORLD, {8, 8, 16}, {1.0, 1.0, 1.0}, grid);
  PETSC_OK(PetscPopErrorHandler());
  EXPECT_EQ(ierr, PETSC_ERR_ARG_INCOMP); // h = 1/8 in x, 1/16 in z
  PETSC_OK(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  ierr = GridCreate(PETSC_COMM_WORLD, {8, 2, 8}, {1.0, 0.25, 1.0}, grid);
  PETSC_OK(PetscPopErrorHandler());
  EXPECT_EQ(ierr, PETSC_ERR_ARG_OUTOFRANGE); // one h, but 2 < 4 cells in y
}

TEST(GridOptions, ReadsScalarAndVectorForms) {
  Grid grid;
  PETSC_OK(PetscOptionsSetValue(nullptr, "-t_grid_n", "6,8,10"));
  PETSC_OK(PetscOptionsSetValue(nullptr, "-t_domain_length", "3,4,5"));
  ASSERT_EQ(GridCreateFromOptions(PETSC_COMM_WORLD, "t_", grid), 0);
  EXPECT_EQ(grid.n[2], 10);
  EXPECT_DOUBLE_EQ(grid.h, 0.5);
  PETSC_OK(GridDestroy(grid));
  PETSC_OK(PetscOptionsClearValue(nullptr, "-t_grid_n"));
  PETSC_OK(PetscOptionsClearValue(nullptr, "-t_domain_length"));
}

// Samples a smooth field at the points of a staggered layout (component c = field index).
void Sample(const Grid &grid, Staggering where, Vec v, const Field f[3]) {
  PetscScalar ****a;
  PETSC_OK(DMDAVecGetArrayDOF(grid.vec, v, &a));
  PETSC_OK(ForOwned(grid, [&](PetscInt i, PetscInt j, PetscInt k) {
    for (int c = 0; c < 3; ++c) {
      auto x = GridPoint(grid, where, c, i, j, k);
      a[k][j][i][c] = f[c](x[0], x[1], x[2]);
    }
  }));
  PETSC_OK(DMDAVecRestoreArrayDOF(grid.vec, v, &a));
}

void SampleCells(const Grid &grid, Vec v, const Field &f) {
  PetscScalar ***a;
  PETSC_OK(DMDAVecGetArray(grid.cell, v, &a));
  PETSC_OK(ForOwned(grid, [&](PetscInt i, PetscInt j, PetscInt k) {
    auto x = GridPoint(grid, Staggering::Cell, 0, i, j, k);
    a[k][j][i] = f(x[0], x[1], x[2]);
  }));
  PETSC_OK(DMDAVecRestoreArray(grid.cell, v, &a));
}

// Max-norm truncation errors of G, D, C_fe, C_ef on smooth periodic fields, box of edge 1.
std::array<PetscReal, 4> TruncationErrors(PetscInt n) {
  Grid grid;
  PETSC_EXPECT_OK(GridCreate(PETSC_COMM_WORLD, {n, n, n}, {1.0, 1.0, 1.0}, grid));
  const PetscReal w = 2 * M_PI;
  Field p = [&](PetscReal x, PetscReal y, PetscReal z) {
    return std::sin(w * x) * std::cos(w * y) * std::sin(2 * w * z);
  };
  Field gp[3] = {[&](PetscReal x, PetscReal y, PetscReal z) {
                   return w * std::cos(w * x) * std::cos(w * y) * std::sin(2 * w * z);
                 },
                 [&](PetscReal x, PetscReal y, PetscReal z) {
                   return -w * std::sin(w * x) * std::sin(w * y) * std::sin(2 * w * z);
                 },
                 [&](PetscReal x, PetscReal y, PetscReal z) {
                   return 2 * w * std::sin(w * x) * std::cos(w * y) * std::cos(2 * w * z);
                 }};
  // u = (sin(w y), sin(w z), sin(w x)): div u = 0, curl u = (-w cos(w z), -w cos(w x), -w cos(w
  // y)).
  Field u[3] = {[&](PetscReal, PetscReal y, PetscReal) { return std::sin(w * y); },
                [&](PetscReal, PetscReal, PetscReal z) { return std::sin(w * z); },
                [&](PetscReal x, PetscReal, PetscReal) { return std::sin(w * x); }};
  Field curl[3] = {[&](PetscReal, PetscReal, PetscReal z) { return -w * std::cos(w * z); },
                   [&](PetscReal x, PetscReal, PetscReal) { return -w * std::cos(w * x); },
                   [&](PetscReal, PetscReal y, PetscReal) { return -w * std::cos(w * y); }};
  // v = (cos(w x) sin(w y), 0, 0) with div v = -w sin(w x) sin(w y).
  Field v[3] = {
      [&](PetscReal x, PetscReal y, PetscReal) { return std::cos(w * x) * std::sin(w * y); },
      [&](PetscReal, PetscReal, PetscReal) { return 0.0; },
      [&](PetscReal, PetscReal, PetscReal) { return 0.0; }};
  Field divv = [&](PetscReal x, PetscReal y, PetscReal) {
    return -w * std::sin(w * x) * std::sin(w * y);
  };

  Vec pc, dc, dexact, fa, fb, fexact;
  PETSC_EXPECT_OK(DMCreateGlobalVector(grid.cell, &pc));
  PETSC_EXPECT_OK(VecDuplicate(pc, &dc));
  PETSC_EXPECT_OK(VecDuplicate(pc, &dexact));
  PETSC_EXPECT_OK(DMCreateGlobalVector(grid.vec, &fa));
  PETSC_EXPECT_OK(VecDuplicate(fa, &fb));
  PETSC_EXPECT_OK(VecDuplicate(fa, &fexact));
  std::array<PetscReal, 4> err{};
  auto maxdiff = [](Vec a, Vec b) {
    PETSC_EXPECT_OK(VecAXPY(a, -1.0, b));
    return Norm(a);
  };

  SampleCells(grid, pc, p);
  PETSC_EXPECT_OK(ApplyGradient(grid, pc, fa));
  Sample(grid, Staggering::Face, fexact, gp);
  err[0] = maxdiff(fa, fexact);

  Sample(grid, Staggering::Face, fa, v);
  PETSC_EXPECT_OK(ApplyDivergence(grid, fa, dc));
  SampleCells(grid, dexact, divv);
  err[1] = maxdiff(dc, dexact);

  Sample(grid, Staggering::Face, fa, u);
  PETSC_EXPECT_OK(ApplyCurlFaceToEdge(grid, fa, fb));
  Sample(grid, Staggering::Edge, fexact, curl);
  err[2] = maxdiff(fb, fexact);

  Sample(grid, Staggering::Edge, fa, u);
  PETSC_EXPECT_OK(ApplyCurlEdgeToFace(grid, fa, fb));
  Sample(grid, Staggering::Face, fexact, curl);
  err[3] = maxdiff(fb, fexact);

  PETSC_EXPECT_OK(VecDestroy(&pc));
  PETSC_EXPECT_OK(VecDestroy(&dc));
  PETSC_EXPECT_OK(VecDestroy(&dexact));
  PETSC_EXPECT_OK(VecDestroy(&fa));
  PETSC_EXPECT_OK(VecDestroy(&fb));
  PETSC_EXPECT_OK(VecDestroy(&fexact));
  PETSC_EXPECT_OK(GridDestroy(grid));
  return err;
}

TEST(GridOperators, SecondOrderOnSmoothFields) {
  const auto coarse = TruncationErrors(16), fine = TruncationErrors(32);
  const char *names[4] = {"G", "D", "C_fe", "C_ef"};
  for (int m = 0; m < 4; ++m) {
    const PetscReal order = std::log2(coarse[m] / fine[m]);
    EXPECT_GT(order, 1.9) << names[m] << ": errors " << coarse[m] << " -> " << fine[m];
    EXPECT_LT(order, 2.1) << names[m];
    EXPECT_LT(fine[m], 0.05 * 2 * M_PI) << names[m];
  }
}

} // namespace
