// The generalized IB coupling; the equations are stated in coupling.hpp.
#include "ib/coupling.hpp"

#include "grid/log_stage.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

namespace flagella {

namespace {

const char *const MotorReactionTypes[] = {"absorb", "spread", "MotorReaction", "MOTOR_REACTION_",
                                          nullptr};

} // namespace

PetscErrorCode CouplingParamsFromOptions(MPI_Comm comm, CouplingParams &params) {
  PetscEnum reaction = (PetscEnum)params.motor_reaction;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Generalized IB coupling", "IB");
  PetscCall(PetscOptionsInt("-ib_kernel_width",
                            "Delta function width c = m h, m an integer in [1, 8] (eq. 24)",
                            "IBCoupling", params.kernel_width, &params.kernel_width, nullptr));
  PetscCall(PetscOptionsReal("-ib_alpha", "Translational slip drag alpha (g/(um s)), eq. 21",
                             "IBCoupling", params.alpha, &params.alpha, nullptr));
  PetscCall(PetscOptionsReal("-ib_beta", "Rotational slip drag beta (g um/s), eq. 23", "IBCoupling",
                             params.beta, &params.beta, nullptr));
  PetscCall(PetscOptionsEnum("-ib_motor_reaction",
                             "Motor node loads: absorb (taken by the cell body) or spread",
                             "IBCoupling", MotorReactionTypes, reaction, &reaction, nullptr));
  PetscOptionsEnd();
  params.motor_reaction = (MotorReaction)reaction;
  PetscCheck(params.kernel_width >= 1 && params.kernel_width <= 8, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_kernel_width must be an integer in [1, 8], got %" PetscInt_FMT,
             params.kernel_width);
  PetscCheck(params.alpha > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_alpha must be positive (large means little slip), got %g", (double)params.alpha);
  PetscCheck(params.beta > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_beta must be positive (large means little slip), got %g", (double)params.beta);
  PetscFunctionReturn(0);
}

PetscErrorCode IBCoupling::Setup(const Grid &grid, const RodSet &rods, const CouplingParams &params,
                                 FluidModel *fluid) {
  PetscFunctionBeginUser;
  grid_ = &grid;
  rods_ = &rods;
  params_ = params;
  fluid_ = fluid;
  PetscCall(transfer_.Setup(grid, (int)params.kernel_width));
  // Zero, not uninitialized: both are written out (fluid.pvd, rods' velocity) before the first
  // right-hand side.
  PetscCall(DMCreateGlobalVector(grid.vec, &fb_));
  PetscCall(DMCreateGlobalVector(grid.vec, &u_));
  PetscCall(VecZeroEntries(fb_));
  PetscCall(VecZeroEntries(u_));
  laws_.clear();
  const size_t K = rods.rods.size();
  nodes_.resize(K), loads_.resize(K), velocities_.resize(K);
  for (size_t r = 0; r < K; ++r) {
    const PetscInt M = rods.rods[r].M;
    loads_[r].Resize(M);
    velocities_[r].V.assign(M, Eigen::Vector3d::Zero());
    velocities_[r].Omega.assign(M, Eigen::Vector3d::Zero());
  }
  PetscFunctionReturn(0);
}

PetscErrorCode IBCoupling::Destroy() {
  PetscFunctionBeginUser;
  PetscCall(transfer_.Destroy());
  PetscCall(VecDestroy(&fb_));
  PetscCall(VecDestroy(&u_));
  PetscFunctionReturn(0);
}

void IBCoupling::ComputeLoads(double t, std::vector<RodNodes> &nodes,
                              std::vector<RodLoads> &loads) {
  for (size_t r = 0; r < nodes.size(); ++r) {
    const RodParams &rod = rods_->rods[r];
    nodes[r].X[0] = rod.motor_position;
    nodes[r].q[0] = rod.motor->NodeTriad(t, nodes[r].q[0]);
  }
  loads.resize(nodes.size());
  for (size_t r = 0; r < nodes.size(); ++r) {
    loads[r].Resize(nodes[r].size());
    loads[r].SetZero();
  }
  for (auto &law : laws_) law->AddLoads(*rods_, t, nodes, loads);
}

void IBCoupling::LawLoads(double t, const std::vector<RodNodes> &nodes,
                          std::vector<RodLoads> &loads, std::vector<RodLoads> &between,
                          bool with_between) {
  for (auto *l : {&loads, &between}) {
    l->resize(nodes.size());
    for (size_t r = 0; r < nodes.size(); ++r) {
      (*l)[r].Resize(nodes[r].size());
      (*l)[r].SetZero();
    }
  }
  for (auto &law : laws_)
    if (with_between || !law->BetweenRods())
      law->AddLoads(*rods_, t, nodes, law->BetweenRods() ? between : loads);
}

void IBCoupling::CrossRodJacobian(double t, PetscReal dt, const std::vector<RodNodes> &nodes,
                                  const std::vector<Eigen::Vector3d> *V,
                                  std::vector<CrossRodBlock> &blocks) {
  blocks.clear();
  for (auto &law : laws_) law->AddCrossRodJacobian(*rods_, t, nodes, V, dt, blocks);
}

void IBCoupling::AcceptStep(const std::vector<RodNodes> &nodes) {
  for (auto &law : laws_) law->AcceptStep(*rods_, nodes);
}

double IBCoupling::ContactRange() const {
  double range = 0;
  for (const auto &law : laws_)
    if (law->BetweenRods()) range = std::max(range, law->Range());
  return range;
}

PetscErrorCode IBCoupling::Evaluate(double t, PetscReal dt, std::vector<RodNodes> &nodes,
                                    std::vector<RodVelocities> &velocities) {
  static LogStage loads, spread, fluid, interpolate;
  PetscFunctionBeginUser;
  PetscCall(InLogStage("Rod loads", loads, [&] {
    ComputeLoads(t, nodes, loads_);
    return PetscErrorCode(0);
  }));
  PetscCall(InLogStage("Spreading", spread, [&] {
    GatherSpreadLoads(nodes);
    return transfer_.SpreadMeanFree(X_, f_, n_, fb_);
  }));
  PetscCall(InLogStage("Fluid solve", fluid, [&] { return fluid_->Velocity(fb_, dt, u_); }));
  PetscCall(InLogStage("Interpolation", interpolate, [&] { return InterpolateAtNodes(nodes); }));
  SlipAndMotor(t, nodes, velocities);
  velocities_ = velocities;
  PetscFunctionReturn(0);
}

// X_, f_, n_: the nodes that spread and their loads (all but the motor nodes with absorb).
void IBCoupling::GatherSpreadLoads(const std::vector<RodNodes> &nodes) {
  const bool spread_motor = params_.motor_reaction == MOTOR_REACTION_SPREAD;
  X_.clear(), f_.clear(), n_.clear();
  for (size_t r = 0; r < nodes.size(); ++r)
    for (size_t k = spread_motor ? 0 : 1; k < nodes[r].size(); ++k) {
      X_.push_back(nodes[r].X[k]);
      f_.push_back(loads_[r].f[k]);
      n_.push_back(loads_[r].n[k]);
    }
}

// U_, W_: the fluid's velocity and angular velocity at every node, over all rods in order.
PetscErrorCode IBCoupling::InterpolateAtNodes(const std::vector<RodNodes> &nodes) {
  PetscFunctionBeginUser;
  X_.clear();
  for (const auto &rod : nodes) X_.insert(X_.end(), rod.X.begin(), rod.X.end());
  PetscCall(transfer_.Interpolate(u_, X_, U_, W_));
  PetscFunctionReturn(0);
}

// The slip law (eq. 21, 23) on U_, W_ and the loads, and the motor nodes' motion (motor.hpp).
void IBCoupling::SlipAndMotor(double t, const std::vector<RodNodes> &nodes,
                              std::vector<RodVelocities> &velocities) const {
  velocities.resize(nodes.size());
  size_t j = 0;
  for (size_t r = 0; r < nodes.size(); ++r) {
    const RodParams &rod = rods_->rods[r];
    const size_t M = nodes[r].size();
    auto &vel = velocities[r];
    vel.V.resize(M), vel.Omega.resize(M);
    for (size_t k = 0; k < M; ++k, ++j) {
      const Eigen::Vector3d D3 = TriadFromQuaternion(nodes[r].q[k]).col(2);
      vel.V[k] = U_[j] + loads_[r].f[k] / (params_.alpha * rod.ds);
      vel.Omega[k] = W_[j] + loads_[r].n[k].dot(D3) * D3 / (params_.beta * rod.ds);
    }
    vel.V[0].setZero();
    const Motor &motor = *rod.motor;
    const Eigen::Vector3d &a = motor.Axis();
    vel.Omega[0] = motor.Prescribed() ? motor.AngularVelocity(t)
                                      : motor.NodeRate(-loads_[r].n[0].dot(a), vel.Omega[1].dot(a),
                                                       params_.beta * rod.ds) *
                                            a;
  }
}

// Three places in a cell near the box's centre (a corner, the centre, one in between) at
// which the mobilities are measured and averaged.
std::array<Eigen::Vector3d, 3> IBCoupling::MeasurePlaces() const {
  const Eigen::Vector3d centre(grid_->length[0] / 2, grid_->length[1] / 2, grid_->length[2] / 2);
  const double h = grid_->h;
  return {centre, centre + h * Eigen::Vector3d(0.5, 0.5, 0.5),
          centre + h * Eigen::Vector3d(0.25, 0.5, 0.75)};
}

PetscErrorCode IBCoupling::SettledResponse(const std::vector<Eigen::Vector3d> &X,
                                           const std::vector<Eigen::Vector3d> &f,
                                           const std::vector<Eigen::Vector3d> &n,
                                           const std::vector<Eigen::Vector3d> &probes,
                                           const std::function<std::vector<double>()> &watched) {
  PetscFunctionBeginUser;
  PetscCheck(!fluid_->StateVelocity(), PETSC_COMM_SELF, PETSC_ERR_ARG_WRONGSTATE,
             "the local and near-field mobilities are defined for the Stokes model only");
  PetscCall(transfer_.SpreadMeanFree(X, f, n, fb_));
  // Each load is unrelated to the last: a warm start from it can be worse than zero. The solve
  // is repeated from its own result until the watched values settle, so a fluid solver set to a
  // fixed number of multigrid cycles measures the converged response.
  PetscCall(fluid_->ResetInitialGuess());
  std::vector<double> value, previous;
  for (int repeat = 0; repeat < 100; ++repeat) {
    PetscCall(fluid_->Velocity(fb_, 0, u_));
    PetscCall(transfer_.Interpolate(u_, probes, U_, W_));
    previous = value;
    value = watched();
    double change = 0, size = 0;
    for (size_t i = 0; i < value.size() && repeat > 0; ++i) {
      change = std::max(change, std::abs(value[i] - previous[i]));
      size = std::max(size, std::abs(value[i]));
    }
    if (repeat > 0 && change <= 1e-8 * size) break;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode IBCoupling::LocalMobility(PetscReal ds, PetscReal *m_t, PetscReal *m_r) {
  const PetscReal reach = 2 * params_.kernel_width * grid_->h;
  const std::array<Eigen::Vector3d, 3> places = MeasurePlaces();
  PetscFunctionBeginUser;
  const int J = (int)std::ceil(reach / ds) - 1; // nodes j with |j| ds < reach
  *m_t = *m_r = 0;
  for (const Eigen::Vector3d &place : places)
    for (int c = 0; c < 3; ++c)
      for (int torque = 0; torque < 2; ++torque) {
        std::vector<Eigen::Vector3d> X, f, n;
        for (int j = -J; j <= J; ++j) {
          X.push_back(place + Eigen::Vector3d(0, 0, j * ds));
          f.push_back(Eigen::Vector3d::Zero());
          n.push_back(Eigen::Vector3d::Zero());
          (torque ? n : f).back()[c] = 1;
        }
        // The middle node's velocity.
        const auto middle = [&] { return std::vector<double>{(torque ? W_ : U_)[J][c]}; };
        PetscCall(SettledResponse(X, f, n, X, middle));
        (torque ? *m_r : *m_t) += (torque ? W_ : U_)[J][c] / (3 * places.size());
      }
  PetscCall(fluid_->ResetInitialGuess());
  PetscFunctionReturn(0);
}

PetscErrorCode IBCoupling::MeasureNearField(NearFieldMobility *m, PetscReal *fit_error,
                                            bool rotation) {
  const PetscReal reach = 2 * params_.kernel_width * grid_->h;
  const std::array<Eigen::Vector3d, 3> places = MeasurePlaces();
  const int n = 9; // radii i R / 8
  std::vector<double> rho(n), a(n, 0), c(n, 0);
  PetscFunctionBeginUser;
  for (int i = 0; i < n; ++i) rho[i] = reach * i / (n - 1);
  for (const Eigen::Vector3d &x0 : places)
    for (int dir = 0; dir < 3; ++dir) {
      // A unit force (torque) at x0 along dir; probes at x0 +- rho_i e_d in each direction d.
      std::vector<Eigen::Vector3d> probes;
      for (int i = 0; i < n; ++i)
        for (int d = 0; d < 3; ++d)
          for (int sign : {-1, 1}) probes.push_back(x0 + sign * rho[i] * Eigen::Vector3d::Unit(d));
      // Every probe's velocity.
      const std::vector<Eigen::Vector3d> &response = rotation ? W_ : U_;
      const auto all = [&] {
        std::vector<double> v;
        for (const Eigen::Vector3d &u : response) v.insert(v.end(), u.data(), u.data() + 3);
        return v;
      };
      const Eigen::Vector3d unit = Eigen::Vector3d::Unit(dir), zero = Eigen::Vector3d::Zero();
      PetscCall(
          SettledResponse({x0}, {rotation ? zero : unit}, {rotation ? unit : zero}, probes, all));
      for (int i = 0, p = 0; i < n; ++i)
        for (int d = 0; d < 3; ++d)
          for (int sign = 0; sign < 2; ++sign, ++p) {
            // Along the force: c; normal to it: a (two directions of the three).
            const double w = 1.0 / (2 * places.size() * 3);
            if (d == dir)
              c[i] += w * response[p][dir];
            else
              a[i] += w / 2 * response[p][dir];
          }
    }
  PetscCall(fluid_->ResetInitialGuess());
  *fit_error = FitNearField(reach, rho, a, c, *m);
  PetscFunctionReturn(0);
}

PetscErrorCode IBCoupling::RHS(PetscReal t, PetscReal dt, Vec Y, Vec Ydot) {
  PetscFunctionBeginUser;
  PetscCall(RodStateGetNodes(*rods_, Y, nodes_));
  PetscCall(Evaluate(t, dt, nodes_, velocities_));
  PetscScalar *ydot;
  PetscCall(VecGetArray(Ydot, &ydot));
  PetscInt j = 0;
  for (size_t r = 0; r < nodes_.size(); ++r)
    for (size_t k = 0; k < nodes_[r].size(); ++k, ++j) {
      PetscScalar *d = ydot + kRodNodeDof * j;
      const Eigen::Vector4d qdot = QuaternionRate(velocities_[r].Omega[k], nodes_[r].q[k]);
      for (int c = 0; c < 3; ++c) d[c] = velocities_[r].V[k][c];
      for (int c = 0; c < 4; ++c) d[3 + c] = qdot[c];
    }
  PetscCall(VecRestoreArray(Ydot, &ydot));
  PetscFunctionReturn(0);
}

} // namespace flagella
