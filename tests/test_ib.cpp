// The IB kernel's moment identities and the spread/interpolate pair: adjointness (the power
// identity), total force and torque of the spread field. Runs on any number of ranks.
#include "ib/ib_kernel.hpp"
#include "ib/ib_transfer.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <random>

using namespace flagella;

namespace {

// A PETSc or flagella call that must succeed: ASSERT where the function may return early,
// EXPECT in functions that return a value.
#define PETSC_OK(call) ASSERT_EQ((call), 0)
#define PETSC_EXPECT_OK(call) EXPECT_EQ((call), 0)

TEST(Kernel, MomentIdentities) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> uni(-50, 50);
  for (int m : {1, 2, 3}) {
    for (int trial = 0; trial < 200; ++trial) {
      const double xi = uni(gen);
      double w[32];
      const int first = KernelWeights(xi, m, w);
      double s0 = 0, s1 = 0, s2 = 0;
      for (int l = 0; l < 4 * m; ++l) {
        s0 += w[l];
        s1 += (first + l - xi) * w[l];
        s2 += w[l] * w[l];
      }
      EXPECT_NEAR(s0, 1, 1e-14) << "m=" << m << " xi=" << xi;
      EXPECT_NEAR(s1, 0, 1e-13) << "m=" << m << " xi=" << xi;
      // m interleaved unit lattices, each with sum phi^2 = 3/8, scaled by 1/m^2.
      EXPECT_NEAR(s2, 3.0 / (8 * m), 1e-14) << "m=" << m << " xi=" << xi;
    }
  }
  EXPECT_DOUBLE_EQ(Phi(2.0), 0.0);
  EXPECT_DOUBLE_EQ(Phi(0.0), 0.5);
}

struct TransferFixture : ::testing::TestWithParam<int> {
  Grid grid;
  IBTransfer transfer;
  std::mt19937 gen{11};
  void SetUp() override {
    ASSERT_EQ(GridCreate(PETSC_COMM_WORLD, {16, 16, 16}, {2.0, 2.0, 2.0}, grid), 0);
    ASSERT_EQ(transfer.Setup(grid, GetParam()), 0);
  }
  void TearDown() override {
    PETSC_OK(transfer.Destroy());
    PETSC_OK(GridDestroy(grid));
  }
  // Identical on every rank (same seed), as the rods are.
  std::vector<Vec3> Random(size_t count, double lo, double hi) {
    std::uniform_real_distribution<double> uni(lo, hi);
    std::vector<Vec3> v(count);
    for (auto &x : v) x = Vec3(uni(gen), uni(gen), uni(gen));
    return v;
  }
};

TEST_P(TransferFixture, PowerIdentity) {
  // Positions anywhere in R^3, including outside the box: kernel indices wrap.
  const auto X = Random(40, -3, 5), f = Random(40, -1, 1), n = Random(40, -1, 1);
  Vec u, fb;
  PETSC_OK(DMCreateGlobalVector(grid.vec, &u));
  PETSC_OK(DMCreateGlobalVector(grid.vec, &fb));
  PetscRandom rnd;
  PETSC_OK(PetscRandomCreate(PETSC_COMM_WORLD, &rnd));
  PETSC_OK(VecSetRandom(u, rnd));
  PETSC_OK(PetscRandomDestroy(&rnd));
  std::vector<Vec3> U, W;
  ASSERT_EQ(transfer.Spread(X, f, n, fb), 0);
  ASSERT_EQ(transfer.Interpolate(u, X, U, W), 0);
  double lagrangian = 0, scale = 0;
  for (size_t k = 0; k < X.size(); ++k) {
    lagrangian += f[k].dot(U[k]) + n[k].dot(W[k]);
    scale += f[k].norm() * U[k].norm() + n[k].norm() * W[k].norm();
  }
  PetscScalar eulerian;
  PETSC_OK(VecDot(fb, u, &eulerian));
  eulerian *= grid.cell_volume();
  EXPECT_NEAR(lagrangian, eulerian, 1e-13 * scale);
  EXPECT_GT(scale, 1.0);
  PETSC_OK(VecDestroy(&u));
  PETSC_OK(VecDestroy(&fb));
}

// Sums over the owned faces of component c of weight(x) * fb_c, summed over ranks.
Vec3 FaceMoment(const Grid &grid, Vec fb,
                const std::function<Vec3(const Vec3 &, const Vec3 &)> &g) {
  const PetscScalar ****a;
  PETSC_EXPECT_OK(DMDAVecGetArrayDOFRead(grid.vec, fb, &a));
  Vec3 total = Vec3::Zero();
  PETSC_EXPECT_OK(ForOwned(grid, [&](PetscInt i, PetscInt j, PetscInt k) {
    for (int c = 0; c < 3; ++c) {
      const auto p = GridPoint(grid, Staggering::Face, c, i, j, k);
      Vec3 fc = Vec3::Zero();
      fc[c] = a[k][j][i][c];
      total += g(Vec3(p[0], p[1], p[2]), fc) * grid.cell_volume();
    }
  }));
  PETSC_EXPECT_OK(DMDAVecRestoreArrayDOFRead(grid.vec, fb, &a));
  MPI_Allreduce(MPI_IN_PLACE, total.data(), 3, MPI_DOUBLE, MPI_SUM, grid.comm);
  return total;
}

TEST_P(TransferFixture, SpreadConservesForceAndTorque) {
  // Keep the supports inside the box so that x cross f is meaningful.
  const double margin = 2.5 * GetParam() * grid.h;
  const auto X = Random(30, margin, 2.0 - margin), f = Random(30, -1, 1), n = Random(30, -1, 1);
  Vec fb;
  PETSC_OK(DMCreateGlobalVector(grid.vec, &fb));
  ASSERT_EQ(transfer.Spread(X, f, n, fb), 0);
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
  for (size_t k = 0; k < X.size(); ++k) {
    force += f[k];
    torque += X[k].cross(f[k]) + n[k];
  }
  const Vec3 grid_force = FaceMoment(grid, fb, [](const Vec3 &, const Vec3 &v) { return v; });
  const Vec3 grid_torque =
      FaceMoment(grid, fb, [](const Vec3 &x, const Vec3 &v) { return Vec3(x.cross(v)); });
  EXPECT_LT((grid_force - force).norm(), 1e-12 * X.size());
  EXPECT_LT((grid_torque - torque).norm(), 1e-12 * X.size());
  PETSC_OK(VecDestroy(&fb));
}

INSTANTIATE_TEST_SUITE_P(KernelWidth, TransferFixture, ::testing::Values(1, 2));

TEST(Transfer, RejectsBadKernelWidth) {
  Grid grid;
  ASSERT_EQ(GridCreate(PETSC_COMM_WORLD, {8, 8, 8}, {1.0, 1.0, 1.0}, grid), 0);
  IBTransfer t;
  PETSC_OK(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  EXPECT_EQ(t.Setup(grid, 0), PETSC_ERR_ARG_OUTOFRANGE); // width outside [1, 8]
  EXPECT_EQ(t.Setup(grid, 3), PETSC_ERR_ARG_INCOMP);     // 4 m = 12 cells > 8
  PETSC_OK(PetscPopErrorHandler());
  PETSC_OK(GridDestroy(grid));
}

} // namespace
