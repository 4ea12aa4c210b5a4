// The implicit-explicit split of the rods' right-hand side G (simulation.hpp states the scheme):
// G = L + (G - L), with F(t, Y, Ydot) = Ydot - L(t, Y) the implicit part (IFunction, IJacobian)
// and G - L the explicit one. L is the local part of the coupling: each node moves under its own
// loads through the slip law plus the local mobility of the fluid (IBCoupling::LocalMobility,
// times -ib_local_mobility_scale), which holds the stiff modes, and under the loads between rods
// (repulsion) through the slip and, with -ib_contact_mobility near_field, the fluid's near field
// (near_field.hpp). L's Jacobian is the coloring's within each rod (of the rods' own loads) plus
// the analytic blocks of the loads between rods and of their near field; these list the pairs
// of nodes in contact and those that close within -ib_repulsion_jacobian_steps steps at their
// current rate, at the stiffness they take on at contact (repulsion.hpp). With no fluid, L is
// all of G: the local drag model (rod_drag.hpp).
#pragma once

#include "ib/coupling.hpp"
#include "rod/rod_drag.hpp"

#include <petscts.h>

namespace flagella {

// What the implicit part of a split step moves loads between rods by: the slip alone, the slip
// plus the fluid's near-field mobility (near_field.hpp), or that and the near field of every
// rod's own loads at the other rods' nodes (in a bundle a node moves with its partners' loads
// as well as its own).
enum ContactMobility {
  CONTACT_MOBILITY_SLIP,
  CONTACT_MOBILITY_NEAR_FIELD,
  CONTACT_MOBILITY_NEAR_FIELD_ALL
};

struct SplitParams {
  // Factor on LocalMobility: a margin over the straight line it measures (coiled turns and a
  // neighbouring rod add mobility; two rods at 64^3 from the straight start fail at dt = 2e-5 s
  // with 1 and run with 2).
  PetscReal local_mobility_scale = 2;
  ContactMobility contact_mobility = CONTACT_MOBILITY_NEAR_FIELD;
};

// Reads -ib_local_mobility_scale (> 0) and -ib_contact_mobility.
PetscErrorCode SplitParamsFromOptions(MPI_Comm comm, SplitParams &params);

class ImplicitSplit {
public:
  // Sets the IFunction and IJacobian of ts. With a coupling, L is built from its slip drags and
  // measured mobilities (an instantaneous fluid); without one, L is the drag model `drag`. rods,
  // coupling and ts must outlive the split; Y is the state's layout.
  PetscErrorCode Setup(MPI_Comm comm, TS ts, const RodSet &rods, IBCoupling *coupling,
                       const SplitParams &params, const LocalDrag &drag, Vec Y);
  // Ydot = G(t, Y) - L(t, Y), the explicit part (zero without a fluid).
  PetscErrorCode ExplicitRate(TS ts, PetscReal t, Vec Y, Vec Ydot);
  PetscErrorCode Destroy();

private:
  static PetscErrorCode IFunction(TS ts, PetscReal t, Vec Y, Vec Ydot, Vec F, void *ctx);
  static PetscErrorCode IJacobian(TS ts, PetscReal t, Vec Y, Vec Ydot, PetscReal shift, Mat A,
                                  Mat B, void *ctx);
  static PetscErrorCode OwnRate(void *ctx, PetscReal t, Vec Y, Vec L);
  PetscErrorCode MeasureMobilities(MPI_Comm comm, TS ts);
  // L(t, Y), or with between = false L without the loads between rods (what the coloring
  // differentiates).
  PetscErrorCode LocalRate(PetscReal t, Vec Y, Vec L, bool between);
  // L(t, Y) with the near field of the loads between rods.
  PetscErrorCode Rate(PetscReal t, Vec Y, Vec L);
  PetscErrorCode AddCrossRodJacobian(TS ts, PetscReal t, Vec Y, Mat B);
  PetscErrorCode AddNearFieldJacobian(PetscReal t, Mat B);
  // Under CONTACT_MOBILITY_NEAR_FIELD_ALL: the pairs (k, l) of nodes of different rods within
  // the near field's reach, l not a motor node, in own_pairs_; V_k += M_nf(X_k - X_l) f_l of
  // the rods' own loads f (local_loads_) for each, and B -= its Jacobian, d f_l / d Y taken
  // from the rows of l in J, the coloring's Jacobian of the local rate.
  void FindOwnPairs();
  void GatherOwnLoads(); // own_f_ from local_loads_, and FindOwnPairs
  void AddOwnNearField(std::vector<Eigen::Vector3d> &V);
  PetscErrorCode AddOwnNearFieldJacobian(Mat J, Mat B);
  void FlattenContact();

  const RodSet *rods_ = nullptr;
  IBCoupling *coupling_ = nullptr;
  SplitParams params_;
  LocalDrag drag_;
  LocalDragProblem drag_problem_; // the Jacobian of L within each rod
  Mat jacobian_ = nullptr;        // shift I - dL/dY, with the blocks between rods
  Vec local_rate_ = nullptr;      // L(t, Y), scratch
  std::vector<PetscScalar> jacobian_row_;
  std::vector<RodNodes> local_nodes_;
  std::vector<RodLoads> local_loads_, between_loads_;
  std::vector<CrossRodBlock> cross_blocks_;
  // The near-field mobility of the loads between rods (none: radius 0), and its scratch.
  NearFieldMobility near_field_;
  std::vector<Eigen::Vector3d> contact_X_, contact_f_, contact_V_, node_velocity_;
  std::vector<CrossRodBlock> near_sources_, near_blocks_;
  std::vector<std::pair<int, int>> own_pairs_;
  std::vector<Eigen::Vector3d> own_f_;
};

} // namespace flagella
