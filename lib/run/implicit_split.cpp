// The implicit-explicit split of the rods' right-hand side (implicit_split.hpp).
#include "run/implicit_split.hpp"

#include "rod/rod_kernels.hpp"

#include <petsc/private/matimpl.h>   // Mat::nonzerostate
#include <petsc/private/petscimpl.h> // PetscObjectStateGet

#include <algorithm>

namespace flagella {

namespace {

const char *const ContactMobilityTypes[] = {
    "slip", "near_field", "near_field_all", "ContactMobility", "CONTACT_MOBILITY_", nullptr};

} // namespace

PetscErrorCode SplitParamsFromOptions(MPI_Comm comm, SplitParams &params) {
  PetscEnum contact = (PetscEnum)params.contact_mobility;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Implicit part of split time steps (implicit TS types)",
                    "ImplicitSplit");
  PetscCall(PetscOptionsReal("-ib_local_mobility_scale",
                             "Factor on the measured local mobility of the implicitly integrated "
                             "part (implicit TS types); larger is more stable, less accurate",
                             "ImplicitSplit", params.local_mobility_scale,
                             &params.local_mobility_scale, nullptr));
  PetscCall(PetscOptionsEnum(
      "-ib_contact_mobility",
      "What the implicit part of a split step moves the repulsion between rods by: slip (the "
      "slip law alone), near_field (also the fluid's near-field mobility within the kernel) or "
      "near_field_all (and every rod's own loads move the other rods' nodes by it too)",
      "ImplicitSplit", ContactMobilityTypes, contact, &contact, nullptr));
  PetscCall(PetscOptionsBool("-ib_contact_near_field_torques",
                             "With -ib_contact_mobility near_field_all: every rod's own torques "
                             "also turn the other rods' nodes by the fluid's rotational near "
                             "field, in the implicit part",
                             "ImplicitSplit", params.near_field_torques, &params.near_field_torques,
                             nullptr));
  PetscOptionsEnd();
  params.contact_mobility = (ContactMobility)contact;
  PetscCheck(!params.near_field_torques ||
                 params.contact_mobility == CONTACT_MOBILITY_NEAR_FIELD_ALL,
             comm, PETSC_ERR_ARG_INCOMP,
             "-ib_contact_near_field_torques needs -ib_contact_mobility near_field_all, got %s",
             ContactMobilityTypes[params.contact_mobility]);
  PetscCheck(params.local_mobility_scale > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_local_mobility_scale must be positive, got %g",
             (double)params.local_mobility_scale);
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitSplit::Setup(MPI_Comm comm, TS ts, const RodSet &rods, IBCoupling *coupling,
                                    const SplitParams &params, const LocalDrag &drag, Vec Y) {
  PetscFunctionBeginUser;
  rods_ = &rods;
  coupling_ = coupling;
  params_ = params;
  drag_ = drag;
  if (coupling_) PetscCall(MeasureMobilities(comm, ts));
  drag_problem_.rods = rods_;
  drag_problem_.drag = &drag_;
  drag_problem_.function = OwnRate;
  drag_problem_.context = this;
  PetscCall(LocalDragCreateJacobian(PETSC_COMM_SELF, drag_problem_));
  // The system matrix: the within-rod pattern of L's Jacobian plus the blocks of loads between
  // rods, which come and go with the contacts. Its pattern is that of the rows IJacobian
  // assembles (NodeRows), so that it, and LU's round-off, depend on the state alone: a restart
  // continues bit for bit.
  const PetscInt n = kRodNodeDof * rods.NumNodes();
  node_rod_.resize(rods.NumNodes());
  for (PetscInt k = 0; k < rods.NumNodes(); ++k) node_rod_[k] = (int)rods.RodOf(k);
  PetscCall(MatCreateSeqBAIJ(PETSC_COMM_SELF, kRodNodeDof, n, n, 0, nullptr, &jacobian_));
  PetscCall(VecDuplicate(Y, &local_rate_));
  PetscCall(TSSetIFunction(ts, nullptr, IFunction, this));
  PetscCall(TSSetIJacobian(ts, jacobian_, jacobian_, IJacobian, this));
  PetscFunctionReturn(0);
}

// L of the coupling: the slip drags, and the local mobility of the fluid (IBCoupling::
// LocalMobility), which holds the stiff modes (stretch, shear and bending at the node scale,
// which move a node against its own drag); the hydrodynamic interaction beyond the node scale
// is in G - L. With two or more rods, the near field of the loads between them.
PetscErrorCode ImplicitSplit::MeasureMobilities(MPI_Comm comm, TS ts) {
  TSType type;
  PetscFunctionBeginUser;
  PetscCall(TSGetType(ts, &type));
  const CouplingParams &coupling = coupling_->Params();
  drag_.zeta_t = coupling.alpha;
  drag_.zeta_r = coupling.beta;
  drag_.axial_rotation = true;
  PetscReal ds = PETSC_MAX_REAL;
  for (const RodParams &rod : rods_->rods) ds = std::min(ds, rod.ds);
  PetscCall(coupling_->LocalMobility(ds, &drag_.mobility_t, &drag_.mobility_r));
  drag_.mobility_t *= params_.local_mobility_scale;
  drag_.mobility_r *= params_.local_mobility_scale;
  PetscCall(PetscPrintf(comm,
                        "flagella: -ts_type %s integrates the local coupling implicitly: "
                        "mobility m_t = %.4g um/(g s), m_r = %.4g 1/(g um s)\n",
                        type, (double)drag_.mobility_t, (double)drag_.mobility_r));
  if (rods_->rods.size() >= 2 && params_.contact_mobility != CONTACT_MOBILITY_SLIP) {
    PetscReal fit_error;
    PetscCall(coupling_->MeasureNearField(&near_field_, &fit_error));
    const Eigen::Vector3d D(coupling_->ContactRange(), 0, 0);
    const Eigen::Matrix3d M0 = near_field_.Fitted(Eigen::Vector3d::Zero()),
                          MD = near_field_.Fitted(D);
    PetscCall(PetscPrintf(comm,
                          "flagella: the repulsion moves the nodes within %.4g um also by the "
                          "fluid's near field: M(0) = %.4g um/(g s), M(D) = %.4g along, %.4g "
                          "across (fitted within %.2g of M(0))\n",
                          near_field_.radius, M0(0, 0), MD(0, 0), MD(1, 1), (double)fit_error));
  }
  if (rods_->rods.size() >= 2 && params_.near_field_torques) {
    PetscReal fit_error;
    PetscCall(coupling_->MeasureNearField(&rotation_, &fit_error, true));
    PetscCall(PetscPrintf(comm,
                          "flagella: the rods' torques turn the other rods' nodes within %.4g "
                          "um by the fluid's rotational near field: M_rot(0) = %.4g 1/(g um s) "
                          "(fitted within %.2g of M_rot(0))\n",
                          rotation_.radius, rotation_.Fitted(Eigen::Vector3d::Zero())(0, 0),
                          (double)fit_error));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitSplit::ExplicitRate(TS ts, PetscReal t, Vec Y, Vec Ydot) {
  PetscFunctionBeginUser;
  if (!coupling_) {
    PetscCall(VecZeroEntries(Ydot)); // G is all implicit
    PetscFunctionReturn(0);
  }
  PetscReal dt;
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(coupling_->RHS(t, dt, Y, Ydot));
  PetscCall(CachedRate(t, Y));
  PetscCall(VecAXPY(Ydot, -1, local_rate_));
  PetscFunctionReturn(0);
}

// The loads of every law of the coupling through the local mobility, those between rods
// (repulsion) through the slip alone; with no fluid, the drag model. The motor nodes are taken
// from Y, not from their motors at t, so that L depends on t only through the motor rate (the
// Rosenbrock types assume that the implicit part depends on t weakly; they lose an order
// otherwise).
PetscErrorCode ImplicitSplit::LocalRate(PetscReal t, Vec Y, Vec L, bool between) {
  PetscFunctionBeginUser;
  if (!coupling_) {
    PetscCall(LocalDragRHS(*rods_, drag_, t, Y, L));
  } else {
    PetscCall(RodStateGetNodes(*rods_, Y, local_nodes_));
    coupling_->LawLoads(t, local_nodes_, local_loads_, between_loads_, between);
    PetscCall(LocalDragRates(*rods_, drag_, t, local_nodes_, local_loads_, L,
                             between ? &between_loads_ : nullptr));
  }
  PetscFunctionReturn(0);
}

// What the coloring differentiates, within each rod (IJacobian adds the loads between rods).
PetscErrorCode ImplicitSplit::OwnRate(void *ctx, PetscReal t, Vec Y, Vec L) {
  return static_cast<ImplicitSplit *>(ctx)->LocalRate(t, Y, L, false);
}

// LocalRate with the near-field mobility of the loads between rods added (near_field.hpp,
// -ib_contact_mobility near_field): they move every node within the kernel's reach as the fluid
// near them does. IJacobian adds its Jacobian.
PetscErrorCode ImplicitSplit::Rate(PetscReal t, Vec Y, Vec L) {
  PetscFunctionBeginUser;
  PetscCall(LocalRate(t, Y, L, true));
  if (near_field_.radius == 0) PetscFunctionReturn(0);
  // LocalRate left the nodes and the loads between rods of Y in local_nodes_, between_loads_.
  FlattenContact();
  std::vector<Eigen::Vector3d> &V = contact_V_;
  V.assign(contact_X_.size(), Eigen::Vector3d::Zero());
  std::vector<int> sources;
  for (int k = 0; k < (int)V.size(); ++k)
    if (contact_f_[k].squaredNorm() > 0) sources.push_back(k);
  AddNearFieldVelocities(near_field_, contact_X_, sources, contact_f_, V);
  if (params_.contact_mobility == CONTACT_MOBILITY_NEAR_FIELD_ALL) AddOwnNearField(V);
  PetscScalar *l;
  PetscCall(VecGetArray(L, &l));
  for (size_t k = 0; k < V.size(); ++k)
    if (!rods_->IsMotorNode((PetscInt)k))
      for (int c = 0; c < 3; ++c) l[kRodNodeDof * k + c] += V[k][c];
  if (rotation_.radius > 0) AddOwnRotation(l);
  PetscCall(VecRestoreArray(L, &l));
  PetscFunctionReturn(0);
}

// contact_X_, contact_f_: the nodes of local_nodes_ and the forces of between_loads_, over all
// rods in order; the motor nodes' forces are zero unless they are spread (-ib_motor_reaction).
void ImplicitSplit::FlattenContact() {
  contact_X_.clear(), contact_f_.clear();
  const bool spread_motor = coupling_->Params().motor_reaction == MOTOR_REACTION_SPREAD;
  for (size_t r = 0; r < local_nodes_.size(); ++r)
    for (size_t k = 0; k < local_nodes_[r].size(); ++k) {
      contact_X_.push_back(local_nodes_[r].X[k]);
      contact_f_.push_back(k > 0 || spread_motor ? between_loads_[r].f[k]
                                                 : Eigen::Vector3d::Zero().eval());
    }
}

void ImplicitSplit::FindOwnPairs() {
  own_pairs_.clear();
  ForEachNodePairWithin(contact_X_, node_rod_, near_field_.radius,
                        [&](int k, int l, const Eigen::Vector3d &, double) {
                          if (!rods_->IsMotorNode(l)) own_pairs_.push_back({k, l});
                          if (!rods_->IsMotorNode(k)) own_pairs_.push_back({l, k});
                        });
}

// Needs contact_X_ (FlattenContact) and local_loads_.
void ImplicitSplit::GatherOwnLoads() {
  own_f_.clear(), own_n_.clear(), own_q_.clear();
  for (const RodLoads &loads : local_loads_) {
    own_f_.insert(own_f_.end(), loads.f.begin(), loads.f.end());
    own_n_.insert(own_n_.end(), loads.n.begin(), loads.n.end());
  }
  for (const RodNodes &nodes : local_nodes_)
    own_q_.insert(own_q_.end(), nodes.q.begin(), nodes.q.end());
  FindOwnPairs();
}

void ImplicitSplit::AddOwnRotation(PetscScalar *L) {
  own_omega_.assign(own_n_.size(), Eigen::Vector3d::Zero());
  for (const auto &[k, l] : own_pairs_)
    own_omega_[k] += rotation_.Matrix(contact_X_[k] - contact_X_[l]) * own_n_[l];
  for (size_t k = 0; k < own_omega_.size(); ++k) {
    if (rods_->IsMotorNode((PetscInt)k) || own_omega_[k].squaredNorm() == 0) continue;
    const Eigen::Vector4d qdot = QuaternionRate(own_omega_[k], own_q_[k]);
    for (int c = 0; c < 4; ++c) L[kRodNodeDof * k + 3 + c] += qdot[c];
  }
}

// source_rows_[l] of every source l of the own pairs, from J's rows of l, node by node. The
// rate of X_l (l not a motor node) is f_l (1/(zeta_t ds) + m_t) (LocalDragRates), so d f_l / d Y
// is J's rows of X_l over that factor. J's rows of q_l are d R(omega(q_l, n_l), q_l) / d Y, with
// R the quaternion rate and omega the node's angular velocity (NodeAngularVelocity), so
// d n_l / d Y = B^+ (those rows - C in q_l's own columns), B = d R / d n_l (4 x 3, of full rank
// while m_r > 0: the slip turns only about D3) and C = d R / d q_l at n_l.
PetscErrorCode ImplicitSplit::SourceRowsOf(Mat J) {
  PetscFunctionBeginUser;
  source_rows_.resize(own_n_.size());
  std::vector<char> done(own_n_.size(), 0);
  for (const auto &pair : own_pairs_) {
    const int l = pair.second;
    if (done[l]) continue;
    done[l] = 1;
    // J's 7 rows of l, a 7 x 7 block for each node their columns touch.
    std::vector<SourceRows> &out = source_rows_[l];
    std::vector<Eigen::Matrix<double, kRodNodeDof, kRodNodeDof>> J_l;
    out.clear();
    for (int e = 0; e < kRodNodeDof; ++e) {
      PetscInt ncols;
      const PetscInt *cj;
      const PetscScalar *vj;
      PetscCall(MatGetRow(J, kRodNodeDof * l + e, &ncols, &cj, &vj));
      for (PetscInt i = 0; i < ncols; ++i) {
        const PetscInt m = cj[i] / kRodNodeDof;
        size_t at = 0;
        while (at < out.size() && out[at].node != m) ++at;
        if (at == out.size())
          out.push_back({m, {}}), J_l.push_back(decltype(J_l)::value_type::Zero());
        J_l[at](e, cj[i] % kRodNodeDof) = vj[i];
      }
      PetscCall(MatRestoreRow(J, kRodNodeDof * l + e, &ncols, &cj, &vj));
    }
    const double ds = rods_->rods[node_rod_[l]].ds;
    const double factor = 1 / (drag_.zeta_t * ds) + drag_.mobility_t;
    for (size_t i = 0; i < out.size(); ++i) {
      out[i].S.setZero();
      out[i].S.topRows<3>() = J_l[i].topRows<3>() / factor;
    }
    if (rotation_.radius == 0) continue;
    const Eigen::Vector3d &n = own_n_[l];
    const auto rate_l = [&](const Eigen::Vector4d &y, const Eigen::Vector3d &torque) {
      const Eigen::Quaterniond q(y[0], y[1], y[2], y[3]);
      return QuaternionRate(NodeAngularVelocity(drag_, ds, q, torque), q);
    };
    const Eigen::Quaterniond &ql = own_q_[l];
    const Eigen::Vector4d yl(ql.w(), ql.x(), ql.y(), ql.z());
    Eigen::Matrix<double, 4, 3> B;
    for (int c = 0; c < 3; ++c) B.col(c) = rate_l(yl, Eigen::Vector3d::Unit(c)); // linear in n
    Eigen::Matrix4d C;
    const double h = 1e-6;
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector4d e = h * Eigen::Vector4d::Unit(c);
      C.col(c) = (rate_l(yl + e, n) - rate_l(yl - e, n)) / (2 * h);
    }
    const Eigen::Matrix<double, 3, 4> B_plus = (B.transpose() * B).inverse() * B.transpose();
    for (size_t i = 0; i < out.size(); ++i) {
      Eigen::Matrix<double, 4, kRodNodeDof> dR = J_l[i].bottomRows<4>();
      if (out[i].node == l) dR.rightCols<4>() -= C;
      out[i].S.bottomRows<3>() = B_plus * dR;
    }
  }
  PetscFunctionReturn(0);
}

// The rows of q_k of the Jacobian of q_k' += R(M_rot(X_k - X_l) n_l, q_k), subtracted (R is
// linear in both), with d n_l / d Y from source_rows_.
void ImplicitSplit::AddOwnRotationRows(int k, int l) {
  const Eigen::Vector3d &n = own_n_[l];
  // G: d R(omega, q_k) / d omega; H: d R(omega_kl, q) / d q at q_k.
  const Eigen::Vector3d dX = contact_X_[k] - contact_X_[l];
  const Eigen::Matrix3d M = rotation_.Matrix(dX);
  const Eigen::Vector3d omega = M * n;
  Eigen::Matrix<double, 4, 3> G;
  for (int c = 0; c < 3; ++c) G.col(c) = QuaternionRate(Eigen::Vector3d::Unit(c), own_q_[k]);
  Eigen::Matrix4d H;
  for (int c = 0; c < 4; ++c) {
    const Eigen::Vector4d e = Eigen::Vector4d::Unit(c);
    H.col(c) = QuaternionRate(omega, Eigen::Quaterniond(e[0], e[1], e[2], e[3]));
  }
  const Eigen::Matrix<double, 4, 3> GM = G * M;
  for (const SourceRows &r : source_rows_[l])
    jacobian_rows_.Block(r.node).bottomRows<4>() -= GM * r.S.bottomRows<3>();
  // The near field's own dependence on X_k - X_l, and q_k's.
  const Eigen::Matrix<double, 4, 3> GD = G * rotation_.Derivative(dX, n);
  jacobian_rows_.Block(k).block<4, 3>(3, 0) -= GD;
  jacobian_rows_.Block(l).block<4, 3>(3, 0) += GD;
  jacobian_rows_.Block(k).block<4, 4>(3, 3) -= H;
}

void ImplicitSplit::AddOwnNearField(std::vector<Eigen::Vector3d> &V) {
  GatherOwnLoads();
  for (const auto &[k, l] : own_pairs_)
    V[k] += near_field_.Matrix(contact_X_[k] - contact_X_[l]) * own_f_[l];
}

// The rows of X_k of the Jacobian of V_k += M_nf(X_k - X_l) f_l, subtracted, with d f_l / d Y
// from source_rows_.
void ImplicitSplit::AddOwnNearFieldRows(int k, int l) {
  const Eigen::Vector3d dX = contact_X_[k] - contact_X_[l];
  const Eigen::Matrix3d M = near_field_.Matrix(dX);
  for (const SourceRows &r : source_rows_[l])
    jacobian_rows_.Block(r.node).topRows<3>() -= M * r.S.topRows<3>();
  // The near field's own dependence on X_k - X_l.
  const Eigen::Matrix3d D = near_field_.Derivative(dX, own_f_[l]);
  jacobian_rows_.Block(k).topLeftCorner<3, 3>() -= D;
  jacobian_rows_.Block(l).topLeftCorner<3, 3>() += D;
}

// F(t, Y, Ydot) = Ydot - L(t, Y).
PetscErrorCode ImplicitSplit::IFunction(TS, PetscReal t, Vec Y, Vec Ydot, Vec F, void *ctx) {
  auto *split = static_cast<ImplicitSplit *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(split->CachedRate(t, Y));
  PetscCall(VecWAXPY(F, -1, split->local_rate_, Ydot));
  PetscFunctionReturn(0);
}

// A Vec's id and state name its values (PETSc increases the state with every change).
PetscErrorCode ImplicitSplit::CachedRate(PetscReal t, Vec Y) {
  PetscObjectId id;
  PetscObjectState state;
  PetscFunctionBeginUser;
  PetscCall(PetscObjectGetId((PetscObject)Y, &id));
  PetscCall(PetscObjectStateGet((PetscObject)Y, &state));
  if (rate_known_ && id == rate_id_ && state == rate_state_ && t == rate_time_)
    PetscFunctionReturn(0);
  rate_known_ = false;
  PetscCall(Rate(t, Y, local_rate_));
  rate_known_ = true, rate_id_ = id, rate_state_ = state, rate_time_ = t;
  PetscFunctionReturn(0);
}

// dF/dY + shift dF/dYdot = shift I - dL/dY.
PetscErrorCode ImplicitSplit::IJacobian(TS ts, PetscReal t, Vec Y, Vec, PetscReal shift, Mat A,
                                        Mat B, void *ctx) {
  auto *split = static_cast<ImplicitSplit *>(ctx);
  PetscFunctionBeginUser;
  Mat J = split->drag_problem_.J;
  PetscCall(LocalDragComputeJacobian(split->drag_problem_, t, Y, J));
  split->blocks_.clear(), split->own_pairs_.clear();
  if (split->coupling_) PetscCall(split->CrossRodBlocks(ts, t, Y));
  // AddNearFieldBlocks left the loads at Y in local_loads_ and its nodes in contact_X_.
  if (split->coupling_ && split->near_field_.radius > 0 &&
      split->params_.contact_mobility == CONTACT_MOBILITY_NEAR_FIELD_ALL)
    split->GatherOwnLoads();
  PetscCall(split->AssembleJacobian(shift, J, B));
  if (A != B) {
    PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitSplit::AssembleJacobian(PetscReal shift, Mat J, Mat B) {
  PetscFunctionBeginUser;
  const auto by_row = [](const CrossRodBlock &a, const CrossRodBlock &b) { return a.k < b.k; };
  std::stable_sort(blocks_.begin(), blocks_.end(), by_row);
  std::stable_sort(own_pairs_.begin(), own_pairs_.end(),
                   [](const auto &a, const auto &b) { return a.first < b.first; });
  if (!own_pairs_.empty()) PetscCall(SourceRowsOf(J));
  const PetscInt nodes = rods_->NumNodes();
  jacobian_rows_.Begin(nodes);
  size_t b = 0, p = 0;
  for (PetscInt k = 0; k < nodes; ++k) {
    jacobian_rows_.StartNode();
    for (int c = 0; c < kRodNodeDof; ++c) {
      const PetscInt row = kRodNodeDof * k + c;
      PetscInt ncols;
      const PetscInt *cols;
      const PetscScalar *vals;
      jacobian_rows_.Add(c, row, shift);
      PetscCall(MatGetRow(J, row, &ncols, &cols, &vals));
      for (PetscInt j = 0; j < ncols; ++j) jacobian_rows_.Add(c, cols[j], -vals[j]);
      PetscCall(MatRestoreRow(J, row, &ncols, &cols, &vals));
    }
    for (; b < blocks_.size() && blocks_[b].k == k; ++b)
      for (int c = 0; c < 3; ++c)
        for (int d = 0; d < 3; ++d)
          jacobian_rows_.Add(c, kRodNodeDof * blocks_[b].l + d, blocks_[b].dfdx(c, d));
    for (; p < own_pairs_.size() && own_pairs_[p].first == k; ++p)
      if (!rods_->IsMotorNode(k)) {
        AddOwnNearFieldRows(k, own_pairs_[p].second);
        if (rotation_.radius > 0) AddOwnRotationRows(k, own_pairs_[p].second);
      }
    jacobian_rows_.EndNode();
  }
  PetscCall(jacobian_rows_.SetInto(B));
  PetscFunctionReturn(0);
}

// blocks_ of the loads between rods: the slip mobility of the row's node (loads between rods
// move by the slip alone) times d f_k/d X_l, and times the self block d f_k/d X_k = -d f_k/d X_l
// of each pair (RepulsionJacobian); then their near field.
PetscErrorCode ImplicitSplit::CrossRodBlocks(TS ts, PetscReal t, Vec Y) {
  const RodSet &rods = *rods_;
  PetscFunctionBeginUser;
  PetscCall(RodStateGetNodes(rods, Y, local_nodes_));
  // The velocities of the last right-hand side (in a Rosenbrock step, the one at Y) predict
  // which pairs the step closes.
  PetscReal dt;
  PetscCall(TSGetTimeStep(ts, &dt));
  std::vector<Eigen::Vector3d> &V = node_velocity_;
  V.clear();
  for (const RodVelocities &v : coupling_->Velocities()) V.insert(V.end(), v.V.begin(), v.V.end());
  coupling_->CrossRodJacobian(t, dt, local_nodes_,
                              (PetscInt)V.size() == rods.NumNodes() ? &V : nullptr, cross_blocks_);
  for (const CrossRodBlock &b : cross_blocks_) {
    if (rods.IsMotorNode(b.k)) continue; // a motor node does not move
    const PetscReal mobility = 1 / (drag_.zeta_t * rods.rods[rods.RodOf(b.k)].ds);
    blocks_.push_back({b.k, b.l, -mobility * b.dfdx});
    blocks_.push_back({b.k, b.k, mobility * b.dfdx});
  }
  if (near_field_.radius > 0) AddNearFieldBlocks(t);
  PetscFunctionReturn(0);
}

// blocks_ of -d V/d X of the near-field velocity of Rate at the nodes in local_nodes_, from the
// repulsion's blocks in cross_blocks_; the motor nodes do not move.
void ImplicitSplit::AddNearFieldBlocks(PetscReal t) {
  coupling_->LawLoads(t, local_nodes_, local_loads_, between_loads_);
  FlattenContact();
  const bool spread_motor = coupling_->Params().motor_reaction == MOTOR_REACTION_SPREAD;
  near_sources_.clear();
  for (const CrossRodBlock &b : cross_blocks_)
    if (spread_motor || !rods_->IsMotorNode(b.k)) near_sources_.push_back(b);
  NearFieldJacobian(near_field_, contact_X_, contact_f_, near_sources_, near_blocks_);
  for (const CrossRodBlock &b : near_blocks_)
    if (!rods_->IsMotorNode(b.k)) blocks_.push_back({b.k, b.l, -b.dfdx});
}

void NodeRows::Begin(PetscInt nodes) {
  if ((PetscInt)node_mark_.size() != nodes) {
    sum_.assign((size_t)kBlock * nodes, 0);
    node_mark_.assign(nodes, 0);
    stamp_ = 0;
  }
  row_start_.assign(1, 0);
  cols_.clear(), vals_.clear();
}

void NodeRows::StartNode() {
  ++stamp_;
  touched_.clear();
}

void NodeRows::EndNode() {
  std::sort(touched_.begin(), touched_.end());
  for (PetscInt m : touched_) {
    cols_.push_back(m);
    vals_.insert(vals_.end(), &sum_[(size_t)kBlock * m], &sum_[(size_t)kBlock * (m + 1)]);
  }
  row_start_.push_back((PetscInt)cols_.size());
}

PetscErrorCode NodeRows::SetInto(Mat B) {
  PetscFunctionBeginUser;
  PetscCall(MatSetOption(B, MAT_ROW_ORIENTED, PETSC_FALSE)); // whole blocks, by columns
  PetscCall(
      MatSeqBAIJSetPreallocationCSR(B, kRodNodeDof, row_start_.data(), cols_.data(), vals_.data()));
  // The pattern changes with the contacts, which a BAIJ matrix's preallocation does not record
  // in its nonzero state, and a numeric refactorization rounds differently from a first one (a
  // restart would not continue bit for bit): a new nonzero state makes every LU of B start
  // afresh (ordering and symbolic factorization of the graph of nodes, ~0.1 ms with rods in
  // contact at 64^3).
  ++B->nonzerostate;
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitSplit::Destroy() {
  PetscFunctionBeginUser;
  PetscCall(LocalDragProblemDestroy(drag_problem_));
  PetscCall(VecDestroy(&local_rate_));
  PetscCall(MatDestroy(&jacobian_));
  PetscFunctionReturn(0);
}

} // namespace flagella
