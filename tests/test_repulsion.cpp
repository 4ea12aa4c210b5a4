// Repulsion between rods: pairwise balance, direction, range, and the cell list against a
// direct sum over all pairs.
#include "repulsion.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace flagella;
using Eigen::Vector3d;

namespace {

TEST(Repulsion, CellListMatchesDirectSumAndBalances) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> uni(0, 0.3);
  const int count = 600;
  std::vector<Vector3d> X(count);
  std::vector<int> rod(count);
  std::vector<double> ds(count);
  for (int k = 0; k < count; ++k) {
    X[k] = Vector3d(uni(gen), uni(gen), uni(gen));
    rod[k] = k % 3;
    ds[k] = 0.02 + 0.01 * rod[k];
  }
  RepulsionParams params;
  std::vector<Vector3d> f(count, Vector3d::Zero()), g(count, Vector3d::Zero());
  const long pairs = AddRepulsion(params, X, rod, ds, f);
  long direct_pairs = 0;
  for (int k = 0; k < count; ++k)
    for (int l = k + 1; l < count; ++l) {
      const Vector3d r = X[k] - X[l];
      const double d = r.norm();
      if (rod[k] == rod[l] || d >= params.distance) continue;
      const Vector3d force =
          0.5 * (ds[k] + ds[l]) * params.stiffness * (1 - d / params.distance) * r / d;
      g[k] += force;
      g[l] -= force;
      ++direct_pairs;
    }
  EXPECT_GT(pairs, 50);
  EXPECT_EQ(pairs, direct_pairs);
  Vector3d total = Vector3d::Zero();
  for (int k = 0; k < count; ++k) {
    EXPECT_LT((f[k] - g[k]).norm(), 1e-12);
    total += f[k];
  }
  EXPECT_LT(total.norm(), 1e-12);
}

TEST(Repulsion, PushesApartWithinRangeOnly) {
  RepulsionParams params;
  std::vector<Vector3d> X = {Vector3d(0, 0, 0), Vector3d(0.01, 0, 0), Vector3d(0.0, 0.05, 0)};
  std::vector<int> rod = {0, 1, 1};
  std::vector<double> ds = {0.04, 0.04, 0.04};
  std::vector<Vector3d> f(3, Vector3d::Zero());
  EXPECT_EQ(AddRepulsion(params, X, rod, ds, f), 1); // node 2 is beyond D, node 1 same rod
  const double magnitude = 0.04 * 200 * (1 - 0.01 / 0.04);
  EXPECT_NEAR(f[0].x(), -magnitude, 1e-14);
  EXPECT_NEAR(f[1].x(), magnitude, 1e-14);
  EXPECT_EQ(f[2].norm(), 0.0);
}

} // namespace

namespace {

TEST(Repulsion, JacobianMatchesCentredDifferences) {
  // Random points of three rods in a small cube (many pairs within range): every listed
  // block d f_k/d X_l against centred differences of AddRepulsion, and the unlisted self
  // blocks d f_k/d X_k = -sum_l d f_k/d X_l (each pair force depends on X_k - X_l only).
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> uni(0, 0.1);
  const int count = 60;
  std::vector<Vector3d> X(count);
  std::vector<int> rod(count);
  std::vector<double> ds(count);
  for (int k = 0; k < count; ++k) {
    X[k] = Vector3d(uni(gen), uni(gen), uni(gen));
    rod[k] = k % 3;
    ds[k] = 0.02 + 0.01 * rod[k];
  }
  RepulsionParams params;
  std::vector<CrossRodBlock> blocks;
  RepulsionJacobian(params, X, rod, ds, blocks);
  ASSERT_GT(blocks.size(), 20u);
  auto forces = [&](const std::vector<Vector3d> &Y) {
    std::vector<Vector3d> f(count, Vector3d::Zero());
    AddRepulsion(params, Y, rod, ds, f);
    return f;
  };
  const double eps = 1e-7;
  std::vector<Eigen::Matrix3d> self(count, Eigen::Matrix3d::Zero());
  double worst = 0, scale = 0;
  for (const CrossRodBlock &b : blocks) {
    EXPECT_NE(rod[b.k], rod[b.l]);
    Eigen::Matrix3d fd;
    for (int c = 0; c < 3; ++c) {
      std::vector<Vector3d> plus = X, minus = X;
      plus[b.l][c] += eps, minus[b.l][c] -= eps;
      fd.col(c) = (forces(plus)[b.k] - forces(minus)[b.k]) / (2 * eps);
    }
    worst = std::max(worst, (fd - b.dfdx).norm());
    scale = std::max(scale, b.dfdx.norm());
    self[b.k] -= b.dfdx;
  }
  EXPECT_LT(worst, 1e-5 * scale);
  for (int k = 0; k < count; ++k) {
    Eigen::Matrix3d fd;
    for (int c = 0; c < 3; ++c) {
      std::vector<Vector3d> plus = X, minus = X;
      plus[k][c] += eps, minus[k][c] -= eps;
      fd.col(c) = (forces(plus)[k] - forces(minus)[k]) / (2 * eps);
    }
    EXPECT_LT((fd - self[k]).norm(), 1e-5 * scale) << "node " << k;
  }
}

} // namespace
