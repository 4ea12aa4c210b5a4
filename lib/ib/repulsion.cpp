// Repulsion between rods by a cell list, and its Jacobian (repulsion.hpp).
#include "ib/repulsion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace flagella {

namespace {

std::int64_t CellKey(long i, long j, long k) {
  // 21 bits per direction: positions within +-1e6 cells of the origin.
  const std::int64_t off = 1 << 20;
  return ((i + off) << 42) | ((j + off) << 21) | (k + off);
}

// Calls visit(k, l, r = X_k - X_l, d = |r|, c = c_r times the mean spacing) for every pair
// of nodes k < l of different rods with 0 < d < D (times reach, the larger with carried forces:
// their pairs interact out to D (1 + lambda / c)).
template <typename Visit>
long ForEachPair(const RepulsionParams &params, const std::vector<Eigen::Vector3d> &X,
                 const std::vector<int> &rod, const std::vector<double> &ds, Visit visit,
                 double reach = 1, const CarriedForces *carried = nullptr) {
  if (carried) {
    const double c_min = params.stiffness * *std::min_element(ds.begin(), ds.end());
    for (const auto &pair : *carried)
      reach = std::max(reach, c_min > 0 ? 1 + pair.second / c_min : HUGE_VAL);
    reach = std::min(reach, 1e6); // a spring of c_r = 0 carries no force anyway
  }
  const double D = reach * params.distance;
  std::unordered_map<std::int64_t, std::vector<int>> cells;
  auto cell_of = [D](const Eigen::Vector3d &x) {
    return Eigen::Vector3i((int)std::floor(x[0] / D), (int)std::floor(x[1] / D),
                           (int)std::floor(x[2] / D));
  };
  for (int k = 0; k < (int)X.size(); ++k) {
    const Eigen::Vector3i c = cell_of(X[k]);
    cells[CellKey(c[0], c[1], c[2])].push_back(k);
  }
  long pairs = 0;
  for (int k = 0; k < (int)X.size(); ++k) {
    const Eigen::Vector3i c = cell_of(X[k]);
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const auto it = cells.find(CellKey(c[0] + di, c[1] + dj, c[2] + dk));
          if (it == cells.end()) continue;
          for (int l : it->second) {
            if (l <= k || rod[l] == rod[k]) continue;
            const Eigen::Vector3d r = X[k] - X[l];
            const double d = r.norm();
            if (d >= D || d == 0) continue;
            visit(k, l, r, d, 0.5 * (ds[k] + ds[l]) * params.stiffness);
            ++pairs;
          }
        }
  }
  return pairs;
}

double Carried(const CarriedForces *carried, int k, int l) {
  if (!carried) return 0;
  const auto it = carried->find({k, l});
  return it == carried->end() ? 0 : it->second;
}

} // namespace

long AddRepulsion(const RepulsionParams &params, const std::vector<Eigen::Vector3d> &X,
                  const std::vector<int> &rod, const std::vector<double> &ds,
                  std::vector<Eigen::Vector3d> &f, const CarriedForces *carried) {
  const double D = params.distance;
  long pairs = 0;
  ForEachPair(
      params, X, rod, ds,
      [&](int k, int l, const Eigen::Vector3d &r, double d, double c) {
        const double g = c * (1 - d / D) + Carried(carried, k, l);
        if (g <= 0) return;
        const Eigen::Vector3d force = g * (r / d);
        f[k] += force;
        f[l] -= force;
        ++pairs;
      },
      1, carried);
  return pairs;
}

void UpdateCarriedForces(const RepulsionParams &params, const std::vector<Eigen::Vector3d> &X,
                         const std::vector<int> &rod, const std::vector<double> &ds,
                         CarriedForces &carried) {
  const double D = params.distance;
  CarriedForces next;
  ForEachPair(
      params, X, rod, ds,
      [&](int k, int l, const Eigen::Vector3d &, double d, double c) {
        const double g = c * (1 - d / D) + Carried(&carried, k, l);
        if (g > 0) next[{k, l}] = g;
      },
      1, &carried);
  carried.swap(next);
}

void RepulsionJacobian(const RepulsionParams &params, const std::vector<Eigen::Vector3d> &X,
                       const std::vector<int> &rod, const std::vector<double> &ds,
                       std::vector<CrossRodBlock> &blocks, const std::vector<Eigen::Vector3d> *V,
                       double dt, const CarriedForces *carried) {
  const double D = params.distance, horizon = params.jacobian_steps * dt;
  blocks.clear();
  const auto visit = [&](int k, int l, const Eigen::Vector3d &r, double d, double c) {
    // The force g r / d, g = lambda + c (1 - d/D), acts out to D (1 + lambda / c).
    const double lambda = Carried(carried, k, l), g = lambda + c * (1 - d / D);
    if (g <= 0 && V) { // not in contact: listed if it closes within the horizon
      const double rate = r.dot((*V)[k] - (*V)[l]) / d;
      if (g - c / D * std::min(0.0, rate) * horizon <= 0) return;
    }
    // d f_k/d r = g / d (I - r r^T / d^2) - c / D r r^T / d^2, r = X_k - X_l; out of contact
    // its limit from inside, -c r r^T / (d^2 D).
    const Eigen::Matrix3d rr = r * r.transpose() / (d * d);
    Eigen::Matrix3d A = -c / D * rr;
    if (g > 0) A += g / d * (Eigen::Matrix3d::Identity() - rr);
    blocks.push_back({k, l, -A}); // d f_k/d X_l
    blocks.push_back({l, k, -A}); // d f_l/d X_k (f_l = -f_k, d r/d X_k = I)
  };
  ForEachPair(params, X, rod, ds, visit, horizon > 0 ? std::max(1.0, params.jacobian_reach) : 1,
              carried);
}

} // namespace flagella
