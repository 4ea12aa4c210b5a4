// Repulsion between rods by a cell list, and its Jacobian (repulsion.hpp).
#include "ib/repulsion.hpp"

#include <algorithm>
#include <cmath>

namespace flagella {

namespace {

// Calls visit(k, l, r = X_k - X_l, d = |r|, c = c_r times the mean spacing) for every pair
// of nodes k < l of different rods with 0 < d < D times reach, and for every pair beyond that
// whose carried force acts that far (out to D (1 + lambda / c)).
template <typename Visit>
long ForEachPair(const RepulsionParams &params, const std::vector<Eigen::Vector3d> &X,
                 const std::vector<int> &rod, const std::vector<double> &ds, Visit visit,
                 double reach = 1, const CarriedForces *carried = nullptr) {
  const double D = params.distance, R = reach * D;
  long pairs = 0;
  const auto call = [&](int k, int l, const Eigen::Vector3d &r, double d) {
    if (d == 0) return;
    visit(k, l, r, d, 0.5 * (ds[k] + ds[l]) * params.stiffness);
    ++pairs;
  };
  ForEachNodePairWithin(X, rod, R, call);
  if (carried)
    for (const auto &[pair, lambda] : *carried) {
      const auto [k, l] = pair;
      const Eigen::Vector3d r = X[k] - X[l];
      const double d2 = r.squaredNorm(), d = std::sqrt(d2),
                   c = 0.5 * (ds[k] + ds[l]) * params.stiffness;
      // Beyond the cell list's reach by its own test; c = 0: the force stays lambda at any
      // distance.
      if (d2 >= R * R && (c == 0 || d < D * (1 + lambda / c))) call(k, l, r, d);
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
