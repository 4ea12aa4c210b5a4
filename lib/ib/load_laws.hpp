// Load laws: each adds the point forces f_k and torques n_k that the rods apply to the fluid
// (the sign convention of DESIGN.md section 4: what node k pushes into its surroundings).
// The IB coupling sums every registered law; the elastic rod and the repulsion between rods
// are the two laws of the paper (eq. 14-20, 27-28).
#pragma once

#include "ib/repulsion.hpp"
#include "rod/rod.hpp"

#include <memory>
#include <vector>

namespace flagella {

class LoadLaw {
public:
  virtual ~LoadLaw() = default;
  virtual const char *Name() const = 0;
  // Adds this law's loads at time t to `loads` (one RodLoads per rod, sized like `nodes`).
  virtual void AddLoads(const RodSet &rods, double t, const std::vector<RodNodes> &nodes,
                        std::vector<RodLoads> &loads) = 0;
  // Whether the law's loads act between nodes of different rods closer than a kernel width,
  // in equal and opposite pairs: the fluid then carries both nodes alike, and only the slip
  // separates them (the local part of the implicit split moves them by the slip alone).
  virtual bool BetweenRods() const { return false; }
  // The distance within which a law that acts BetweenRods couples two nodes (um).
  virtual double Range() const { return 0; }
  // Appends d f_k/d X_l for node pairs on different rods (node indices over all rods in
  // order), for a law whose forces couple rods: the part of its Jacobian that the within-rod
  // Jacobian of the implicit split misses (implicit_split.hpp). V (the nodes' velocities, over all
  // rods in order, or null) and the step dt let it list pairs that the step can bring into
  // interaction. Laws within a rod add nothing.
  virtual void AddCrossRodJacobian(const RodSet &, double, const std::vector<RodNodes> &,
                                   const std::vector<Eigen::Vector3d> *, double,
                                   std::vector<CrossRodBlock> &) {}
  // A law with a state of its own updates it from the nodes at the end of an accepted step.
  virtual void AcceptStep(const RodSet &, const std::vector<RodNodes> &) {}
};

// The Kirchhoff rod's elastic loads (rod_kernels.hpp), with each rod's own material.
class ElasticLoadLaw final : public LoadLaw {
public:
  const char *Name() const override { return "elastic"; }
  void AddLoads(const RodSet &rods, double t, const std::vector<RodNodes> &nodes,
                std::vector<RodLoads> &loads) override;
};

// Reads -ib_repulsion_distance (> 0), -ib_repulsion_stiffness (>= 0),
// -ib_repulsion_jacobian_steps (>= 0) and -ib_repulsion_jacobian_reach (>= 1).
PetscErrorCode RepulsionParamsFromOptions(MPI_Comm comm, RepulsionParams &params);

// Repulsion between nodes of different rods (repulsion.hpp).
class RepulsionLoadLaw final : public LoadLaw {
public:
  explicit RepulsionLoadLaw(const RepulsionParams &params) : params_(params) {}
  const char *Name() const override { return "repulsion"; }
  bool BetweenRods() const override { return true; }
  double Range() const override { return params_.distance; }
  void AddLoads(const RodSet &rods, double t, const std::vector<RodNodes> &nodes,
                std::vector<RodLoads> &loads) override;
  void AddCrossRodJacobian(const RodSet &rods, double t, const std::vector<RodNodes> &nodes,
                           const std::vector<Eigen::Vector3d> *V, double dt,
                           std::vector<CrossRodBlock> &blocks) override;
  // Under CONTACT_CONSTRAINT, the pairs' forces at the step's end become their carried forces.
  void AcceptStep(const RodSet &rods, const std::vector<RodNodes> &nodes) override;
  long LastPairs() const { return pairs_; }
  // Whether rods touch at these nodes: a pair closer than D (but two motor nodes), or a
  // carried force.
  bool InContact(const RodSet &rods, const std::vector<RodNodes> &nodes);
  const CarriedForces &Carried() const { return carried_; }
  CarriedForces &Carried() { return carried_; }

private:
  RepulsionParams params_;
  long pairs_ = 0;
  CarriedForces carried_;
  const CarriedForces *CarriedOrNull() const {
    return params_.treatment == CONTACT_CONSTRAINT ? &carried_ : nullptr;
  }
  std::vector<Eigen::Vector3d> X_, f_;
  std::vector<int> rod_;
  std::vector<double> ds_;
  std::vector<CrossRodBlock> blocks_;
  void Gather(const RodSet &rods, const std::vector<RodNodes> &nodes);
};

} // namespace flagella
