#include "load_laws.hpp"

namespace flagella {

void ElasticLoadLaw::AddLoads(const RodSet &rods, double, const std::vector<RodNodes> &nodes,
                              std::vector<RodLoads> &loads) {
  for (size_t r = 0; r < nodes.size(); ++r)
    AddElasticLoads(rods.rods[r].material, rods.rods[r].ds, nodes[r], loads[r]);
}

void RepulsionLoadLaw::Gather(const RodSet &rods, const std::vector<RodNodes> &nodes) {
  X_.clear(), rod_.clear(), ds_.clear();
  for (size_t r = 0; r < nodes.size(); ++r)
    for (const auto &x : nodes[r].X) {
      X_.push_back(x);
      rod_.push_back((int)r);
      ds_.push_back(rods.rods[r].ds);
    }
}

void RepulsionLoadLaw::AddCrossRodJacobian(const RodSet &rods, double,
                                           const std::vector<RodNodes> &nodes,
                                           const std::vector<Eigen::Vector3d> *V, double dt,
                                           std::vector<CrossRodBlock> &blocks) {
  Gather(rods, nodes);
  RepulsionJacobian(params_, X_, rod_, ds_, blocks_, V, dt);
  blocks.insert(blocks.end(), blocks_.begin(), blocks_.end());
}

void RepulsionLoadLaw::AddLoads(const RodSet &rods, double, const std::vector<RodNodes> &nodes,
                                std::vector<RodLoads> &loads) {
  Gather(rods, nodes);
  f_.assign(X_.size(), Eigen::Vector3d::Zero());
  pairs_ = AddRepulsion(params_, X_, rod_, ds_, f_);
  size_t j = 0;
  for (size_t r = 0; r < nodes.size(); ++r)
    for (size_t k = 0; k < nodes[r].size(); ++k) loads[r].f[k] += f_[j++];
}

} // namespace flagella
