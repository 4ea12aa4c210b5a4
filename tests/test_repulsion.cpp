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
  params.jacobian_reach = 1; // the exact Jacobian: pairs in contact only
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

TEST(Repulsion, JacobianAnticipatesContactWithinItsReach) {
  // Two nodes of different rods at distances d around D: within D the blocks are the exact
  // derivative (as above); in [D, reach D) the pair is listed with the derivative of the
  // spring just inside D along the line of centres, and nothing across it; beyond reach D, or
  // with reach 1, it is not listed.
  RepulsionParams params;
  const double D = params.distance;
  const Vector3d e = Vector3d(1, 2, -2) / 3;
  const std::vector<int> rod = {0, 1};
  const std::vector<double> ds = {0.02, 0.03};
  const auto blocks_at = [&](double d, double reach) {
    params.jacobian_reach = reach;
    std::vector<CrossRodBlock> blocks;
    RepulsionJacobian(params, {Vector3d(1, 1, 1), Vector3d(1, 1, 1) - d * e}, rod, ds, blocks);
    return blocks;
  };
  // d f_0/d X_1 by centred differences just inside D.
  const std::vector<Vector3d> X = {Vector3d(1, 1, 1), Vector3d(1, 1, 1) - D * (1 - 1e-6) * e};
  const double eps = 1e-10;
  Eigen::Matrix3d inside;
  for (int c = 0; c < 3; ++c) {
    std::vector<Vector3d> plus = X, minus = X, fp(2, Vector3d::Zero()), fm(2, Vector3d::Zero());
    plus[1][c] += eps, minus[1][c] -= eps;
    AddRepulsion(params, plus, rod, ds, fp);
    AddRepulsion(params, minus, rod, ds, fm);
    inside.col(c) = (fp[0] - fm[0]) / (2 * eps);
  }
  const double c_r = params.stiffness * 0.5 * (ds[0] + ds[1]);
  EXPECT_NEAR((inside - c_r / D * e * e.transpose()).norm(), 0, 1e-4 * c_r / D);
  for (double d : {1.0001 * D, 1.5 * D, 1.99 * D}) {
    const auto blocks = blocks_at(d, 2);
    ASSERT_EQ(blocks.size(), 2u) << "d = " << d / D << " D";
    EXPECT_EQ(blocks[0].k, 0);
    EXPECT_EQ(blocks[0].l, 1);
    EXPECT_LT((blocks[0].dfdx - inside).norm(), 1e-4 * c_r / D) << "d = " << d / D << " D";
    EXPECT_LT((blocks[1].dfdx - inside).norm(), 1e-4 * c_r / D) << "d = " << d / D << " D";
  }
  EXPECT_TRUE(blocks_at(2.01 * D, 2).empty());
  EXPECT_TRUE(blocks_at(1.01 * D, 1).empty());
  EXPECT_EQ(blocks_at(0.99 * D, 1).size(), 2u);
}

} // namespace
