// The near-field mobility of point forces: its fit and Jacobian (near_field.hpp).
#include "ib/near_field.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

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
  // The sources: each l with its partners' blocks d f_l / d X_j (a run of `order`) and its
  // self block.
  std::vector<int> order(dfdx.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = (int)i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dfdx[a].k < dfdx[b].k; });
  struct Source {
    int l;
    size_t begin, end;
    Eigen::Matrix3d self;
  };
  std::vector<Source> sources;
  for (size_t i = 0; i < order.size();) {
    Source src{dfdx[order[i]].k, i, i, Eigen::Matrix3d::Zero()};
    for (; i < order.size() && dfdx[order[i]].k == src.l; ++i) src.self -= dfdx[order[i]].dfdx;
    src.end = i;
    sources.push_back(src);
  }
  // The (node k, source) pairs within reach, by k; then each row k's blocks, one per column j
  // (slot[j]: its index in `blocks` while row k is built).
  std::vector<std::pair<int, int>> near;
  for (int s = 0; s < (int)sources.size(); ++s)
    ForEachNear(m.radius, X, sources[s].l, [&](int k) { near.push_back({k, s}); });
  std::sort(near.begin(), near.end());
  std::vector<std::int64_t> slot(X.size(), -1);
  for (size_t i = 0; i < near.size();) {
    const int k = near[i].first;
    const size_t row = blocks.size();
    const auto add = [&](int j, const Eigen::Matrix3d &value) {
      if (slot[j] >= (std::int64_t)row) {
        blocks[slot[j]].dfdx += value;
        return;
      }
      slot[j] = (std::int64_t)blocks.size();
      blocks.push_back({k, j, value});
    };
    for (; i < near.size() && near[i].first == k; ++i) {
      const Source &src = sources[near[i].second];
      const int l = src.l;
      const Eigen::Vector3d r = X[k] - X[l];
      const Eigen::Matrix3d M = m.Matrix(r);
      for (size_t o = src.begin; o < src.end; ++o) add(dfdx[order[o]].l, M * dfdx[order[o]].dfdx);
      add(l, M * src.self);
      if (k != l) {
        const Eigen::Matrix3d D = m.Derivative(r, f[l]);
        add(k, D);
        add(l, -D);
      }
    }
  }
}

} // namespace flagella
