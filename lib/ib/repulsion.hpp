// Repulsion between different flagella (Lim & Peskin 2012, eq. 27-28; DESIGN.md section 6).
//
// Points X(s), X(s') on different rods closer than D repel with the force density
//   f^r(s, s') = c_r (1 - |X(s) - X(s')| / D) (X(s) - X(s')) / |X(s) - X(s')|,
// summed over the nodes s' of the other rods (eq. 27 sums, it does not integrate, over s').
// As a point force on node k this is f^r ds; for a pair of nodes of rods with different
// spacings the mean spacing of the two is used, so that every pair sums to zero exactly.
// The force is applied to the fluid along X_k - X_l (it pushes the rods apart).
// Caveat: images across the periodic boundary do not repel; rods must not approach each
// other through it.
#pragma once

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace flagella {

// How eq. 28 keeps rods apart: its spring alone, or as a constraint (the spring plus the force
// each pair carried at the end of the last step, so that pressed pairs sit at D, not within it).
enum ContactTreatment { CONTACT_SPRING, CONTACT_CONSTRAINT };

struct RepulsionParams {
  ContactTreatment treatment = CONTACT_SPRING;
  double distance = 0.04; // D (um)
  double stiffness = 200; // c_r (g/s^2)
  // RepulsionJacobian also lists the pairs not in contact that close within jacobian_steps
  // steps at their current rate, up to jacobian_reach D apart (see there).
  double jacobian_reach = 3;
  double jacobian_steps = 2;
};

// The force lambda that a pair of nodes k < l (indices over all rods in order) carries over
// from the last step (CONTACT_CONSTRAINT): the pair's force is then max(0, lambda + c (1 - d/D))
// along its line of centres, eq. 28's spring about the force the pair had, and a pair that
// stays pressed moves to d = D.
using CarriedForces = std::map<std::pair<int, int>, double>;

// Calls visit(k, l, r = X_k - X_l, d = |r|) for every pair of nodes k < l of different rods
// (rod[k] is the rod of node k) with d < R, by a cell list of edge R: the cost is linear in the
// number of nodes while each node has a bounded number of others within R. The order of the
// calls depends on X alone.
template <typename Visit>
void ForEachNodePairWithin(const std::vector<Eigen::Vector3d> &X, const std::vector<int> &rod,
                           double R, Visit visit) {
  // 21 bits per direction. Cells beyond +-(2^20 - 2) of the origin (and non-finite positions)
  // are clamped to the last one, which costs time, not pairs: the distance decides.
  constexpr int last = (1 << 20) - 2;
  const auto index = [](double x) {
    return x > -last ? (x < last ? (int)std::floor(x) : last) : -last;
  };
  const auto key = [](const Eigen::Vector3i &c) {
    const std::int64_t off = 1 << 20; // c + off in [1, 2^21)
    return ((c[0] + off) << 42) | ((c[1] + off) << 21) | (c[2] + off);
  };
  std::vector<Eigen::Vector3i> cell(X.size());
  std::vector<std::pair<std::int64_t, int>> sorted(X.size()); // (cell key, node)
  for (size_t k = 0; k < X.size(); ++k) {
    cell[k] = Eigen::Vector3i(index(X[k][0] / R), index(X[k][1] / R), index(X[k][2] / R));
    sorted[k] = {key(cell[k]), (int)k};
  }
  std::sort(sorted.begin(), sorted.end());
  for (int k = 0; k < (int)X.size(); ++k)
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const std::int64_t c = key(cell[k] + Eigen::Vector3i(di, dj, dk));
          for (auto it = std::lower_bound(sorted.begin(), sorted.end(), std::make_pair(c, -1));
               it != sorted.end() && it->first == c; ++it) {
            const int l = it->second;
            if (l <= k || rod[l] == rod[k]) continue;
            const Eigen::Vector3d r = X[k] - X[l];
            const double d2 = r.squaredNorm();
            if (d2 < R * R) visit(k, l, r, std::sqrt(d2));
          }
        }
}

// Adds the repulsion point forces to f (one entry per node). rod[k] is the rod of node k,
// ds[k] its Lagrangian spacing. Uses a cell list of edge D (ForEachNodePairWithin), and visits
// the pairs that carry a force beyond D directly. Returns the number of interacting pairs.
long AddRepulsion(const RepulsionParams &params, const std::vector<Eigen::Vector3d> &X,
                  const std::vector<int> &rod, const std::vector<double> &ds,
                  std::vector<Eigen::Vector3d> &f, const CarriedForces *carried = nullptr);

// After a step: each pair's force at the step's end, max(0, lambda + c (1 - d/D)), becomes its
// carried force; pairs with none are dropped.
void UpdateCarriedForces(const RepulsionParams &params, const std::vector<Eigen::Vector3d> &X,
                         const std::vector<int> &rod, const std::vector<double> &ds,
                         CarriedForces &carried);

// d f_k / d X_l of one interacting pair, k and l on different rods (a 3x3 block).
struct CrossRodBlock {
  int k, l;
  Eigen::Matrix3d dfdx;
};
// The blocks d f_k/d X_l and d f_l/d X_k of every pair in contact (closer than D), with their
// exact derivative (each pair's force depends on X_k - X_l only, so d f_k/d X_k = -d f_k/d X_l:
// the self blocks are not listed). With jacobian_steps > 0 and the step dt, also every pair
// closer than jacobian_reach D that closes within jacobian_steps steps at its current rate of
// approach, d + min(0, d') jacobian_steps dt < D with d' = (V_k - V_l).(X_k - X_l) / d, given
// the nodes' velocities V (without V: every pair closer than jacobian_reach D), with
// the stiffness it takes on at contact (the limit of the exact derivative at d -> D from inside:
// -c/D along the line of centres, nothing across it). The implicit part of a split step
// (implicit_split.hpp) then holds the springs that the step can close instead of meeting them
// explicitly; pairs that stay apart or separate keep their free motion.
void RepulsionJacobian(const RepulsionParams &params, const std::vector<Eigen::Vector3d> &X,
                       const std::vector<int> &rod, const std::vector<double> &ds,
                       std::vector<CrossRodBlock> &blocks,
                       const std::vector<Eigen::Vector3d> *V = nullptr, double dt = 0,
                       const CarriedForces *carried = nullptr);

} // namespace flagella
