// The near-field mobility of point forces: its fit and Jacobian (near_field.hpp).
#include "ib/near_field.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <unordered_map>

namespace flagella {

namespace {

// p(s) and dp/ds of a cubic.
double Cubic(const std::array<double, 4> &p, double s) {
  return p[0] + s * (p[1] + s * (p[2] + s * p[3]));
}
double CubicSlope(const std::array<double, 4> &p, double s) {
  return p[1] + s * (2 * p[2] + s * 3 * p[3]);
}

// Calls visit(k, l) for every node k within the radius of the source node l.
template <typename Visit>
void ForEachNear(double radius, const std::vector<Eigen::Vector3d> &X, int l, Visit visit) {
  // Every node against every source: the sources are the few nodes in contact.
  for (int k = 0; k < (int)X.size(); ++k)
    if ((X[k] - X[l]).squaredNorm() < radius * radius) visit(k);
}

} // namespace

Eigen::Matrix3d NearFieldMobility::Fitted(const Eigen::Vector3d &r) const {
  const double s = r.squaredNorm() / (radius * radius);
  return Cubic(P, s) * Eigen::Matrix3d::Identity() + Cubic(Q, s) * r * r.transpose();
}

Eigen::Matrix3d NearFieldMobility::Matrix(const Eigen::Vector3d &r) const {
  const double s = r.squaredNorm() / (radius * radius);
  if (s >= 1) return Eigen::Matrix3d::Zero();
  return (Cubic(P, s) - Cubic(P, 1)) * Eigen::Matrix3d::Identity() +
         (Cubic(Q, s) - Cubic(Q, 1)) * r * r.transpose();
}

Eigen::Matrix3d NearFieldMobility::Derivative(const Eigen::Vector3d &r,
                                              const Eigen::Vector3d &f) const {
  const double R2 = radius * radius, s = r.squaredNorm() / R2;
  if (s >= 1) return Eigen::Matrix3d::Zero();
  // d/dr [(P - P_R) f + (Q - Q_R) r (r.f)], with ds/dr = 2 r / R^2.
  const double rf = r.dot(f);
  return (2 / R2) * (CubicSlope(P, s) * f + CubicSlope(Q, s) * rf * r) * r.transpose() +
         (Cubic(Q, s) - Cubic(Q, 1)) * (rf * Eigen::Matrix3d::Identity() + r * f.transpose());
}

double FitNearField(double radius, const std::vector<double> &rho, const std::vector<double> &a,
                    const std::vector<double> &c, NearFieldMobility &m) {
  const int n = (int)rho.size();
  Eigen::MatrixXd Ba(n, 4), Bq(n, 4);
  Eigen::VectorXd va(n), vq(n);
  for (int i = 0; i < n; ++i) {
    const double s = rho[i] * rho[i] / (radius * radius);
    for (int p = 0; p < 4; ++p) {
      Ba(i, p) = std::pow(s, p);
      Bq(i, p) = std::pow(s, p) * rho[i] * rho[i]; // Q rho^2 = c - a
    }
    va[i] = a[i];
    vq[i] = c[i] - a[i];
  }
  const Eigen::VectorXd P = Ba.colPivHouseholderQr().solve(va);
  const Eigen::VectorXd Q = Bq.colPivHouseholderQr().solve(vq);
  m.radius = radius;
  for (int p = 0; p < 4; ++p) m.P[p] = P[p], m.Q[p] = Q[p];
  const double worst =
      std::max((Ba * P - va).cwiseAbs().maxCoeff(), (Bq * Q - vq).cwiseAbs().maxCoeff());
  return worst / std::abs(a[0]);
}

void AddNearFieldVelocities(const NearFieldMobility &m, const std::vector<Eigen::Vector3d> &X,
                            const std::vector<int> &sources, const std::vector<Eigen::Vector3d> &f,
                            std::vector<Eigen::Vector3d> &V) {
  for (int l : sources)
    ForEachNear(m.radius, X, l, [&](int k) { V[k] += m.Matrix(X[k] - X[l]) * f[l]; });
}

void NearFieldJacobian(const NearFieldMobility &m, const std::vector<Eigen::Vector3d> &X,
                       const std::vector<Eigen::Vector3d> &f,
                       const std::vector<CrossRodBlock> &dfdx, std::vector<CrossRodBlock> &blocks) {
  blocks.clear();
  // One block per (k, j): the index of each in `blocks`.
  std::unordered_map<std::int64_t, std::size_t> index;
  const auto add = [&](int k, int j, const Eigen::Matrix3d &value) {
    const auto [it, added] =
        index.try_emplace((std::int64_t)k * (std::int64_t)X.size() + j, blocks.size());
    if (added)
      blocks.push_back({k, j, value});
    else
      blocks[it->second].dfdx += value;
  };
  // Per source l: d f_l / d X_j for its partners j, and its self block.
  std::map<int, std::vector<const CrossRodBlock *>> partners;
  for (const CrossRodBlock &b : dfdx) partners[b.k].push_back(&b);
  for (const auto &[l, list] : partners) {
    Eigen::Matrix3d self = Eigen::Matrix3d::Zero();
    for (const CrossRodBlock *b : list) self -= b->dfdx;
    ForEachNear(m.radius, X, l, [&](int k) {
      const Eigen::Vector3d r = X[k] - X[l];
      const Eigen::Matrix3d M = m.Matrix(r);
      for (const CrossRodBlock *b : list) add(k, b->l, M * b->dfdx);
      add(k, l, M * self);
      if (k != l) {
        const Eigen::Matrix3d D = m.Derivative(r, f[l]);
        add(k, k, D);
        add(k, l, -D);
      }
    });
  }
}

} // namespace flagella
