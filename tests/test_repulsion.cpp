// Repulsion between rods: pairwise balance, direction, range, and the cell list against a
// direct sum over all pairs; its Jacobian, and the near-field mobility that moves the rods
// by it in the implicit part.
#include "ib/near_field.hpp"
#include "ib/repulsion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

using namespace flagella;
using Eigen::Vector3d;

namespace {

// `count` nodes at random in [0, side]^2 x [0, height], node k on rod k % rods, with the
// spacing 0.02 + 0.01 rod (um).
struct RandomNodes {
  std::vector<Vector3d> X;
  std::vector<int> rod;
  std::vector<double> ds;
  RandomNodes(unsigned seed, int count, int rods, double side, double height) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> uni(0, 1);
    for (int k = 0; k < count; ++k) {
      const double x = uni(gen), y = uni(gen), z = uni(gen);
      X.push_back(Vector3d(side * x, side * y, height * z));
      rod.push_back(k % rods);
      ds.push_back(0.02 + 0.01 * rod.back());
    }
  }
};

// Eq. 28 about the carried forces (none: eq. 28 alone) summed over every pair of nodes of
// different rods: force max(0, lambda + c (1 - d/D)) along r, c = c_r times the mean spacing.
struct DirectSum {
  std::vector<Vector3d> f;
  long pairs = 0, beyond = 0, released = 0; // pushing; of them beyond D; within D not pushing
};
DirectSum DirectRepulsion(const RepulsionParams &params, const std::vector<Vector3d> &X,
                          const std::vector<int> &rod, const std::vector<double> &ds,
                          const CarriedForces *carried = nullptr) {
  const double D = params.distance;
  DirectSum sum;
  sum.f.assign(X.size(), Vector3d::Zero());
  for (int k = 0; k < (int)X.size(); ++k)
    for (int l = k + 1; l < (int)X.size(); ++l) {
      if (rod[k] == rod[l]) continue;
      const Vector3d r = X[k] - X[l];
      const double d = r.norm(), c = params.stiffness * 0.5 * (ds[k] + ds[l]);
      const auto it = carried ? carried->find({k, l}) : CarriedForces::const_iterator();
      const double lambda = carried && it != carried->end() ? it->second : 0,
                   force = lambda + c * (1 - d / D);
      if (d < D && force <= 0) ++sum.released;
      if (force <= 0) continue;
      sum.f[k] += force * r / d;
      sum.f[l] -= force * r / d;
      ++sum.pairs;
      sum.beyond += d >= D;
    }
  return sum;
}

// f equals the direct sum node by node and sums to zero.
void ExpectDirectSumAndBalance(const std::vector<Vector3d> &f, const DirectSum &direct) {
  Vector3d total = Vector3d::Zero();
  for (size_t k = 0; k < f.size(); ++k) {
    EXPECT_LT((f[k] - direct.f[k]).norm(), 1e-12);
    total += f[k];
  }
  EXPECT_LT(total.norm(), 1e-12);
}

TEST(Repulsion, CellListMatchesDirectSumAndBalances) {
  const int count = 600;
  const auto [X, rod, ds] = RandomNodes(3, count, 3, 0.3, 0.3);
  RepulsionParams params;
  std::vector<Vector3d> f(count, Vector3d::Zero());
  const long pairs = AddRepulsion(params, X, rod, ds, f);
  const DirectSum direct = DirectRepulsion(params, X, rod, ds);
  EXPECT_GT(pairs, 50);
  EXPECT_EQ(pairs, direct.pairs);
  ExpectDirectSumAndBalance(f, direct);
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

// The cell list finds every pair of nodes of different rods within R once, and no other, also
// with nodes on cell faces and coincident nodes, and where R is not a divisor of the box.
TEST(Repulsion, CellListFindsThePairsOfADirectSearch) {
  auto [X, rod, ds] = RandomNodes(5, 300, 3, 0.5, 0.4);
  const double R = 0.07;
  for (int k = 0; k < 20; ++k) X[k][0] = R * (k % 5); // on cell faces
  X[21] = X[20], X[22] = X[20];                       // coincident, rods 0, 1 and 2
  // Beyond the cell keys' range (clamped to the last cell) and not finite (paired with none).
  X[30] = Vector3d(3e6 * R, -5e6 * R, 0.1), X[31] = X[30] + Vector3d(0.5 * R, 0, 0);
  X[32] = Vector3d(std::nan(""), 0.1, 0.1);
  std::set<std::pair<int, int>> direct, found;
  for (int k = 0; k < (int)X.size(); ++k)
    for (int l = k + 1; l < (int)X.size(); ++l)
      if (rod[k] != rod[l] && (X[k] - X[l]).norm() < R) direct.insert({k, l});
  ForEachNodePairWithin(X, rod, R, [&](int k, int l, const Vector3d &r, double d) {
    EXPECT_TRUE(found.insert({k, l}).second) << k << ", " << l << " twice";
    EXPECT_LT(k, l);
    EXPECT_NEAR((X[k] - X[l] - r).norm(), 0, 1e-15);
    EXPECT_NEAR(d, r.norm(), 1e-15);
  });
  EXPECT_GT(direct.size(), 100u);
  EXPECT_EQ(direct.count({30, 31}), 1u);
  EXPECT_EQ(found, direct);
}

// Eq. 28 about carried forces (CONTACT_CONSTRAINT): every pair's force max(0, lambda +
// c (1 - d/D)), also beyond D where lambda reaches, against a direct sum over all pairs.
TEST(Repulsion, CarriedForcesMatchDirectSumAndReachBeyondD) {
  const int count = 400;
  const auto [X, rod, ds] = RandomNodes(7, count, 3, 0.3, 0.3);
  RepulsionParams params;
  params.treatment = CONTACT_CONSTRAINT;
  params.stiffness = 2;
  const double D = params.distance;
  // Carried forces on every pair of different rods within 2 D, the force of the spring at
  // 0.6 D to 1.6 D from the pair's own distance: some pairs beyond D push, some within do not.
  CarriedForces carried;
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> uni(0.6, 1.6);
  for (int k = 0; k < count; ++k)
    for (int l = k + 1; l < count; ++l) {
      const double d = (X[k] - X[l]).norm(), c = params.stiffness * 0.5 * (ds[k] + ds[l]);
      if (rod[k] != rod[l] && d < 2 * D) carried[{k, l}] = c * (d / D - uni(gen) + 1) - c * 0.6;
    }
  std::vector<Vector3d> f(count, Vector3d::Zero());
  const long pairs = AddRepulsion(params, X, rod, ds, f, &carried);
  const DirectSum direct = DirectRepulsion(params, X, rod, ds, &carried);
  EXPECT_GT(direct.beyond, 20);
  EXPECT_GT(direct.released, 20);
  EXPECT_EQ(pairs, direct.pairs);
  ExpectDirectSumAndBalance(f, direct);
  // The step's end: the pushing pairs, with their forces, become the carried forces.
  CarriedForces next = carried;
  UpdateCarriedForces(params, X, rod, ds, next);
  EXPECT_EQ((long)next.size(), direct.pairs);
  for (const auto &[pair, lambda] : next) {
    const auto [k, l] = pair;
    ASSERT_LT(k, l);
    const double c = params.stiffness * 0.5 * (ds[k] + ds[l]);
    const auto it = carried.find(pair);
    EXPECT_NEAR(lambda, (it == carried.end() ? 0 : it->second) + c * (1 - (X[k] - X[l]).norm() / D),
                1e-15);
    EXPECT_GT(lambda, 0);
  }
}

// Two nodes of different rods pressed together by a constant force F, moving by a drag
// (X' = mu f, explicit steps): the spring alone settles at D (1 - F / c), within D, and a
// spring softer than F lets the nodes pass through each other; with the carried force the pair
// settles at D, carrying F, at either stiffness.
TEST(Repulsion, ACarriedForceHoldsAPressedPairAtD) {
  const std::vector<int> rod = {0, 1};
  const std::vector<double> ds = {0.05, 0.05};
  const double F = 0.02, mu = 1;
  const auto settle = [&](ContactTreatment treatment, double stiffness) {
    RepulsionParams params;
    params.treatment = treatment;
    params.stiffness = stiffness;
    const double c = stiffness * 0.05, dt = 0.2 * params.distance / c; // stable for the spring
    std::vector<Vector3d> X = {Vector3d(0, 0, 0), Vector3d(0.9 * params.distance, 0, 0)};
    CarriedForces carried;
    const CarriedForces *lambda = treatment == CONTACT_CONSTRAINT ? &carried : nullptr;
    for (int step = 0; step < 2000; ++step) {
      std::vector<Vector3d> f = {Vector3d(F, 0, 0), Vector3d(-F, 0, 0)};
      AddRepulsion(params, X, rod, ds, f, lambda);
      for (int k = 0; k < 2; ++k) X[k] += dt * mu * f[k];
      if (lambda) UpdateCarriedForces(params, X, rod, ds, carried);
    }
    if (lambda) {
      EXPECT_EQ(carried.size(), 1u);
      EXPECT_NEAR(carried.begin()->second, F, 1e-10);
    }
    return (X[1] - X[0]).x() / params.distance;
  };
  EXPECT_NEAR(settle(CONTACT_SPRING, 20), 1 - F / (20 * 0.05), 1e-10);
  EXPECT_LT(settle(CONTACT_SPRING, 0.2), 0); // too soft: F pushes node 1 through node 0
  EXPECT_NEAR(settle(CONTACT_CONSTRAINT, 0.2), 1, 1e-10);
  EXPECT_NEAR(settle(CONTACT_CONSTRAINT, 20), 1, 1e-10);
}

} // namespace

namespace {

// Every listed block d f_k/d X_l against centred differences of AddRepulsion, and the unlisted
// self blocks d f_k/d X_k = -sum_l d f_k/d X_l (each pair force depends on X_k - X_l only),
// with the pairs' carried forces if any. The nodes are at rest, so that the listed pairs are
// those that push (the exact Jacobian).
void CheckJacobian(const std::vector<Vector3d> &X, const std::vector<int> &rod,
                   const std::vector<double> &ds, const RepulsionParams &params,
                   const CarriedForces *carried) {
  const int count = (int)X.size();
  const std::vector<Vector3d> V(count, Vector3d::Zero());
  std::vector<CrossRodBlock> blocks;
  RepulsionJacobian(params, X, rod, ds, blocks, &V, 1e-5, carried);
  ASSERT_GT(blocks.size(), 20u);
  auto forces = [&](const std::vector<Vector3d> &Y) {
    std::vector<Vector3d> f(count, Vector3d::Zero());
    AddRepulsion(params, Y, rod, ds, f, carried);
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

TEST(Repulsion, JacobianMatchesCentredDifferences) {
  // Random points of three rods in a small cube (many pairs within range), with eq. 28 alone
  // and about carried forces (pairs within 2 D carrying up to the spring's force at 0.5 D,
  // so that pairs beyond D push too).
  const int count = 60;
  const auto [X, rod, ds] = RandomNodes(5, count, 3, 0.1, 0.1);
  RepulsionParams params;
  params.jacobian_reach = 1;
  CheckJacobian(X, rod, ds, params, nullptr);
  params.treatment = CONTACT_CONSTRAINT;
  params.stiffness = 2;
  CarriedForces carried;
  std::mt19937 gen(13);
  std::uniform_real_distribution<double> uni(0, 0.5);
  long beyond = 0;
  for (int k = 0; k < count; ++k)
    for (int l = k + 1; l < count; ++l) {
      const double d = (X[k] - X[l]).norm(), c = params.stiffness * 0.5 * (ds[k] + ds[l]);
      if (rod[k] == rod[l] || d >= 2 * params.distance) continue;
      carried[{k, l}] = c * uni(gen);
      beyond += d > params.distance && carried[{k, l}] > c * (d / params.distance - 1);
    }
  EXPECT_GT(beyond, 5);
  CheckJacobian(X, rod, ds, params, &carried);
}

TEST(Repulsion, JacobianListsThePairsThatCloseWithinTheStep) {
  // Two nodes of different rods at distances d around D: within D the blocks are the exact
  // derivative (as above). Beyond D a pair is listed only if, at its rate of approach, it
  // closes within jacobian_steps steps and is closer than jacobian_reach D (without velocities:
  // if it is closer than jacobian_reach D); it then gets the derivative of the spring just
  // inside D along the line of centres, nothing across it.
  RepulsionParams params;
  params.jacobian_reach = 3;
  params.jacobian_steps = 2;
  const double D = params.distance, dt = 1e-5;
  const Vector3d e = Vector3d(1, 2, -2) / 3;
  const std::vector<int> rod = {0, 1};
  const std::vector<double> ds = {0.02, 0.03};
  // Node 1 at distance d from node 0 along -e, approaching at `speed` (um/s; < 0: receding).
  const auto blocks_at = [&](double d, double speed, bool velocities = true) {
    const std::vector<Vector3d> V = {Vector3d::Zero(), speed * e};
    std::vector<CrossRodBlock> blocks;
    RepulsionJacobian(params, {Vector3d(1, 1, 1), Vector3d(1, 1, 1) - d * e}, rod, ds, blocks,
                      velocities ? &V : nullptr, dt);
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
  // At 1.5 D it closes in two steps at 0.25 D / dt or faster.
  for (double speed : {0.3 * D / dt, 1.0 * D / dt}) {
    const auto blocks = blocks_at(1.5 * D, speed);
    ASSERT_EQ(blocks.size(), 2u) << speed;
    EXPECT_EQ(blocks[0].k, 0);
    EXPECT_EQ(blocks[0].l, 1);
    EXPECT_LT((blocks[0].dfdx - inside).norm(), 1e-4 * c_r / D);
    EXPECT_LT((blocks[1].dfdx - inside).norm(), 1e-4 * c_r / D);
  }
  EXPECT_TRUE(blocks_at(1.5 * D, 0.2 * D / dt).empty());    // too slow
  EXPECT_TRUE(blocks_at(1.5 * D, -1.0 * D / dt).empty());   // receding
  EXPECT_TRUE(blocks_at(3.01 * D, 10 * D / dt).empty());    // beyond the reach
  EXPECT_EQ(blocks_at(2.9 * D, -D / dt, false).size(), 2u); // no velocities: all within reach
  params.jacobian_steps = 0;
  EXPECT_TRUE(blocks_at(1.01 * D, D / dt).empty());
  EXPECT_EQ(blocks_at(0.99 * D, -D / dt).size(), 2u); // in contact: always
}

// A near field of the shape the grid gives (M(0) = 1, smaller along and across r).
NearFieldMobility SampleNearField(double radius) {
  std::vector<double> rho, a, c;
  for (int i = 0; i <= 8; ++i) {
    const double x = i / 8.0, r = radius * x;
    rho.push_back(r);
    a.push_back(1 - 0.3 * x * x + 0.05 * x * x * x * x);
    c.push_back(1 - 0.15 * x * x - 0.02 * x * x * x * x);
  }
  NearFieldMobility m;
  EXPECT_LT(FitNearField(radius, rho, a, c, m), 1e-12); // even polynomials of degree 4: exact
  return m;
}

TEST(NearField, FitVanishesAtItsReachAndMatchesTheMeasuredResponses) {
  const double R = 0.3;
  const NearFieldMobility m = SampleNearField(R);
  const Vector3d e(0.6, 0, 0.8), n(0, 1, 0);
  const double x = 0.5; // rho = R / 2
  EXPECT_NEAR(e.dot(m.Fitted(x * R * e) * e), 1 - 0.15 * x * x - 0.02 * x * x * x * x, 1e-12);
  EXPECT_NEAR(n.dot(m.Fitted(x * R * e) * n), 1 - 0.3 * x * x + 0.05 * x * x * x * x, 1e-12);
  EXPECT_NEAR(m.Matrix(Vector3d::Zero())(0, 0), 1 - (1 - 0.3 + 0.05), 1e-12);
  EXPECT_LT(m.Matrix(R * (1 - 1e-9) * e).norm(), 1e-8);
  EXPECT_EQ(m.Matrix(R * (1 + 1e-9) * e).norm(), 0.0);
}

TEST(NearField, JacobianMatchesCentredDifferencesOfTheVelocities) {
  // Nodes of two rods close together, the repulsion between them as the forces: every block
  // d V_k/d X_j of the near-field velocity against centred differences of
  // AddNearFieldVelocities with the forces recomputed at the moved nodes.
  const int count = 40;
  const auto [X, rod, ds] = RandomNodes(7, count, 2, 0.12, 0.36);
  RepulsionParams params;
  params.jacobian_reach = 1; // the exact Jacobian of the forces
  const NearFieldMobility m = SampleNearField(0.2);
  const auto velocities = [&](const std::vector<Vector3d> &Y) {
    std::vector<Vector3d> f(count, Vector3d::Zero()), V(count, Vector3d::Zero());
    AddRepulsion(params, Y, rod, ds, f);
    std::vector<int> sources;
    for (int k = 0; k < count; ++k)
      if (f[k].squaredNorm() > 0) sources.push_back(k);
    AddNearFieldVelocities(m, Y, sources, f, V);
    return V;
  };
  std::vector<Vector3d> f(count, Vector3d::Zero());
  AddRepulsion(params, X, rod, ds, f);
  std::vector<CrossRodBlock> dfdx, blocks;
  RepulsionJacobian(params, X, rod, ds, dfdx);
  ASSERT_GT(dfdx.size(), 10u);
  NearFieldJacobian(m, X, f, dfdx, blocks);
  std::vector<Eigen::Matrix3d> J(count * count, Eigen::Matrix3d::Zero());
  for (const CrossRodBlock &b : blocks) J[b.k * count + b.l] += b.dfdx;
  const double eps = 1e-8;
  double worst = 0, scale = 0;
  for (int j = 0; j < count; ++j)
    for (int c = 0; c < 3; ++c) {
      std::vector<Vector3d> plus = X, minus = X;
      plus[j][c] += eps, minus[j][c] -= eps;
      const auto Vp = velocities(plus), Vm = velocities(minus);
      for (int k = 0; k < count; ++k) {
        const Vector3d fd = (Vp[k] - Vm[k]) / (2 * eps);
        worst = std::max(worst, (fd - J[k * count + j].col(c)).norm());
        scale = std::max(scale, fd.norm());
      }
    }
  EXPECT_GT(scale, 0);
  EXPECT_LT(worst, 1e-5 * scale);
}

} // namespace
