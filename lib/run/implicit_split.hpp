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
  // Under near_field_all: the rods' own torques turn the other rods' nodes within the kernel's
  // reach by the fluid's rotational near field too (-ib_contact_near_field_torques).
  PetscBool near_field_torques = PETSC_FALSE;
};

// Reads -ib_local_mobility_scale (> 0), -ib_contact_mobility and -ib_contact_near_field_torques.
PetscErrorCode SplitParamsFromOptions(MPI_Comm comm, SplitParams &params);

// A matrix of 7 x 7 blocks (SeqBAIJ, a block a pair of nodes) assembled a node's rows at a
// time: each row's entries are summed in a dense accumulator and set once, a block for each
// node the rows touch, in column order. (MatSetValues into a row that grows moves the row's
// tail for each new entry, and in a bundle a position row holds ~100 entries: the stencils of
// the other rod's nodes nearby. Blocks make LU's ordering and symbolic factorization work on
// nodes, not unknowns, and its numeric one on dense blocks.) Pattern and values depend on the
// rows alone.
class NodeRows {
public:
  void Begin(PetscInt nodes);
  // Starts the rows of the next node k (0, 1, ...).
  void StartNode();
  // Adds v at (kRodNodeDof k + c, col) of the node k started.
  void Add(int c, PetscInt col, PetscScalar v) {
    Block(col / kRodNodeDof)(c, col % kRodNodeDof) += v;
  }
  // The block of the rows of the node k started and the columns of node m, to add to.
  Eigen::Map<Eigen::Matrix<PetscScalar, kRodNodeDof, kRodNodeDof>> Block(PetscInt m) {
    if (node_mark_[m] != stamp_) {
      node_mark_[m] = stamp_, touched_.push_back(m);
      std::fill_n(&sum_[(size_t)kBlock * m], kBlock, 0.0);
    }
    return Eigen::Map<Eigen::Matrix<PetscScalar, kRodNodeDof, kRodNodeDof>>(
        &sum_[(size_t)kBlock * m]);
  }
  void EndNode();
  // B (MATSEQBAIJ, block size kRodNodeDof) holds the rows added since Begin, assembled, and
  // their pattern.
  PetscErrorCode SetInto(Mat B);

private:
  static constexpr int kBlock = kRodNodeDof * kRodNodeDof;
  long stamp_ = 0;
  std::vector<PetscScalar> sum_, vals_; // blocks by columns (B is set MAT_ROW_ORIENTED false)
  std::vector<long> node_mark_;
  std::vector<PetscInt> touched_, row_start_, cols_;
};

class ImplicitSplit {
public:
  // Sets the IFunction and IJacobian of ts. With a coupling, L is built from its slip drags and
  // measured mobilities (an instantaneous fluid); without one, L is the drag model `drag`. rods,
  // coupling and ts must outlive the split; Y is the state's layout.
  PetscErrorCode Setup(MPI_Comm comm, TS ts, const RodSet &rods, IBCoupling *coupling,
                       const SplitParams &params, const LocalDrag &drag, Vec Y);
  // Ydot = G(t, Y) - L(t, Y), the explicit part (zero without a fluid).
  PetscErrorCode ExplicitRate(TS ts, PetscReal t, Vec Y, Vec Ydot);
  // L depends on the laws' own state too (the contacts' carried forces): after that changes,
  // the L kept for the last (t, Y) is no longer it.
  void ForgetRate() { rate_known_ = false; }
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
  // local_rate_ = L(t, Y), kept for the last (t, Y): PETSc evaluates the IFunction and the
  // right-hand side (G - L) at the same point, one after the other.
  PetscErrorCode CachedRate(PetscReal t, Vec Y);
  // blocks_: the 3 x 3 blocks of -dL_X/dX of the loads between rods (with the coupling only).
  PetscErrorCode CrossRodBlocks(TS ts, PetscReal t, Vec Y);
  void AddNearFieldBlocks(PetscReal t);
  // Under CONTACT_MOBILITY_NEAR_FIELD_ALL: the pairs (k, l) of nodes of different rods within
  // the near field's reach (a cell list), l not a motor node, in own_pairs_; V_k += M_nf(X_k - X_l)
  // f_l of the rods' own loads f (local_loads_) for each, and B -= its Jacobian, d f_l / d Y taken
  // once per source l from its rows in J, the coloring's Jacobian of the local rate
  // (SourceRowsOf).
  void FindOwnPairs();
  void GatherOwnLoads(); // own_f_, own_n_, own_q_ from local_loads_ and local_nodes_; FindOwnPairs
  void AddOwnNearField(std::vector<Eigen::Vector3d> &V);
  void AddOwnNearFieldRows(int k, int l);
  // Under near_field_torques: omega_k += M_rot(X_k - X_l) n_l of the rods' own torques n for the
  // own pairs, into the quaternion rates of L; and B -= its Jacobian, d n_l / d Y recovered
  // once per source l from its rows of q_l in J (SourceRowsOf).
  void AddOwnRotation(PetscScalar *L);
  void AddOwnRotationRows(int k, int l);
  // d f_l / d Y (rows 0-2 of S) and, with near_field_torques, d n_l / d Y (rows 3-5) in the
  // columns of one node, for every source l of the own pairs, from J.
  struct SourceRows {
    PetscInt node;
    Eigen::Matrix<double, 6, kRodNodeDof> S;
  };
  PetscErrorCode SourceRowsOf(Mat J);
  // B = shift I - J + blocks_ - the Jacobian of the own pairs' near field.
  PetscErrorCode AssembleJacobian(PetscReal shift, Mat J, Mat B);
  void FlattenContact();

  const RodSet *rods_ = nullptr;
  IBCoupling *coupling_ = nullptr;
  SplitParams params_;
  LocalDrag drag_;
  LocalDragProblem drag_problem_; // the Jacobian of L within each rod
  Mat jacobian_ = nullptr;        // shift I - dL/dY, with the blocks between rods
  Vec local_rate_ = nullptr;      // L(t, Y) of CachedRate
  bool rate_known_ = false;       // and the point it is of
  PetscObjectId rate_id_ = 0;
  PetscObjectState rate_state_ = 0;
  PetscReal rate_time_ = 0;
  NodeRows jacobian_rows_;
  std::vector<CrossRodBlock> blocks_;
  std::vector<RodNodes> local_nodes_;
  std::vector<RodLoads> local_loads_, between_loads_;
  std::vector<CrossRodBlock> cross_blocks_;
  // The near-field mobility of the loads between rods (none: radius 0), and its scratch.
  NearFieldMobility near_field_;
  std::vector<Eigen::Vector3d> contact_X_, contact_f_, contact_V_, node_velocity_;
  std::vector<CrossRodBlock> near_sources_, near_blocks_;
  std::vector<std::pair<int, int>> own_pairs_;
  std::vector<int> node_rod_; // the rod of each node (Setup)
  std::vector<Eigen::Vector3d> own_f_, own_n_, own_omega_;
  std::vector<Eigen::Quaterniond> own_q_;
  NearFieldMobility rotation_; // the rotational near field of a point torque (none: radius 0)
  std::vector<std::vector<SourceRows>> source_rows_; // SourceRowsOf
};

} // namespace flagella
