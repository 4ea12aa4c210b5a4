// The load laws of the paper: the elastic rod and the repulsion between rods (load_laws.hpp).
#include "ib/load_laws.hpp"

#include <iterator>

namespace flagella {

namespace {

const char *const ContactTreatments[] = {"spring", "constraint", "ContactTreatment", "CONTACT_",
                                         nullptr};

} // namespace

PetscErrorCode RepulsionParamsFromOptions(MPI_Comm comm, RepulsionParams &params) {
  PetscEnum treatment = (PetscEnum)params.treatment;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Repulsion between rods (two or more rods)", "Repulsion");
  PetscCall(PetscOptionsEnum("-ib_contact_treatment",
                             "How eq. 28 keeps rods -ib_repulsion_distance apart: spring (its "
                             "spring alone) or constraint (the spring about the force each pair "
                             "carried at the last step's end: pressed pairs sit at D)",
                             "Repulsion", ContactTreatments, treatment, &treatment, nullptr));
  PetscCall(PetscOptionsReal("-ib_repulsion_distance",
                             "Range D of the repulsion between rods (um), eq. 28", "Repulsion",
                             params.distance, &params.distance, nullptr));
  PetscCall(PetscOptionsReal("-ib_repulsion_stiffness",
                             "Stiffness c_r of the repulsion between rods (g/s^2), eq. 28",
                             "Repulsion", params.stiffness, &params.stiffness, nullptr));
  PetscCall(PetscOptionsReal(
      "-ib_repulsion_jacobian_steps",
      "Rod pairs that close within this many steps at their current rate enter the implicit part "
      "of a split step with the repulsion's stiffness at contact (0: pairs in contact only)",
      "Repulsion", params.jacobian_steps, &params.jacobian_steps, nullptr));
  PetscCall(PetscOptionsReal(
      "-ib_repulsion_jacobian_reach",
      "The pairs -ib_repulsion_jacobian_steps looks at: those closer than this many D", "Repulsion",
      params.jacobian_reach, &params.jacobian_reach, nullptr));
  PetscOptionsEnd();
  params.treatment = (ContactTreatment)treatment;
  PetscCheck(params.distance > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_repulsion_distance must be positive, got %g", params.distance);
  PetscCheck(params.stiffness >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_repulsion_stiffness must be non-negative, got %g", params.stiffness);
  PetscCheck(params.jacobian_steps >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_repulsion_jacobian_steps must be non-negative, got %g", params.jacobian_steps);
  PetscCheck(params.jacobian_reach >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_repulsion_jacobian_reach must be at least 1 (a multiple of D), got %g",
             params.jacobian_reach);
  PetscFunctionReturn(0);
}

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

bool RepulsionLoadLaw::InContact(const RodSet &rods, const std::vector<RodNodes> &nodes) {
  if (!carried_.empty()) return true;
  Gather(rods, nodes);
  bool touch = false;
  // Two motor nodes within D never part (AcceptStep leaves them out too).
  ForEachNodePairWithin(X_, rod_, params_.distance,
                        [&](int k, int l, const Eigen::Vector3d &, double) {
                          touch = touch || !(rods.IsMotorNode(k) && rods.IsMotorNode(l));
                        });
  return touch;
}

void RepulsionLoadLaw::AddCrossRodJacobian(const RodSet &rods, double,
                                           const std::vector<RodNodes> &nodes,
                                           const std::vector<Eigen::Vector3d> *V, double dt,
                                           std::vector<CrossRodBlock> &blocks) {
  Gather(rods, nodes);
  RepulsionJacobian(params_, X_, rod_, ds_, blocks_, V, dt, CarriedOrNull());
  blocks.insert(blocks.end(), blocks_.begin(), blocks_.end());
}

void RepulsionLoadLaw::AddLoads(const RodSet &rods, double, const std::vector<RodNodes> &nodes,
                                std::vector<RodLoads> &loads) {
  Gather(rods, nodes);
  f_.assign(X_.size(), Eigen::Vector3d::Zero());
  pairs_ = AddRepulsion(params_, X_, rod_, ds_, f_, CarriedOrNull());
  size_t j = 0;
  for (size_t r = 0; r < nodes.size(); ++r)
    for (size_t k = 0; k < nodes[r].size(); ++k) loads[r].f[k] += f_[j++];
}

void RepulsionLoadLaw::AcceptStep(const RodSet &rods, const std::vector<RodNodes> &nodes) {
  if (params_.treatment != CONTACT_CONSTRAINT) return;
  Gather(rods, nodes);
  UpdateCarriedForces(params_, X_, rod_, ds_, carried_);
  // Two motor nodes (held at their motors) cannot move apart: their pair's force would grow
  // without bound, so it carries none.
  for (auto it = carried_.begin(); it != carried_.end();)
    it = rods.IsMotorNode(it->first.first) && rods.IsMotorNode(it->first.second)
             ? carried_.erase(it)
             : std::next(it);
}

} // namespace flagella
