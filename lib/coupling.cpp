// The generalized IB coupling; the equations are stated in coupling.hpp.
#include "coupling.hpp"

#include <array>
#include <cmath>
#include <functional>

namespace flagella {

namespace {

class StokesModel final : public FluidModel {
public:
  PetscErrorCode Create(const Grid &grid, const FluidParams &params) {
    PetscFunctionBeginUser;
    PetscCall(solver_.Create(grid, params));
    PetscCall(DMCreateGlobalVector(grid.cell, &p_));
    PetscFunctionReturn(0);
  }
  PetscErrorCode Velocity(Vec f, PetscReal, Vec u) override {
    PetscFunctionBeginUser;
    PetscCall(solver_.Solve(f, u));
    f_ = f;
    p_current_ = false;
    PetscFunctionReturn(0);
  }
  // Computed once per solve, from its force f (the coupling's body force, unchanged until the
  // next solve); zero before the first.
  PetscErrorCode Pressure(Vec *p) override {
    PetscFunctionBeginUser;
    if (f_ && !p_current_) PetscCall(solver_.Pressure(f_, p_));
    p_current_ = true;
    *p = p_;
    PetscFunctionReturn(0);
  }
  PetscErrorCode ResetInitialGuess() override { return solver_.ResetInitialGuess(); }
  PetscErrorCode Destroy() override {
    PetscFunctionBeginUser;
    PetscCall(solver_.Destroy());
    PetscCall(VecDestroy(&p_));
    PetscFunctionReturn(0);
  }

private:
  StokesSolver solver_;
  Vec p_ = nullptr;
  Vec f_ = nullptr;        // the force of the last solve (not owned)
  bool p_current_ = false; // p_ is the pressure of f_
};

class NavierStokesModel final : public FluidModel {
public:
  PetscErrorCode Create(const Grid &grid, const FluidParams &params, PetscReal dt) {
    return stepper_.Create(grid, params, dt);
  }
  PetscErrorCode Velocity(Vec f, PetscReal dt, Vec u) override {
    PetscFunctionBeginUser;
    PetscCheck(std::abs(dt - stepper_.TimeStep()) <= 1e-9 * dt, PETSC_COMM_SELF,
               PETSC_ERR_ARG_INCOMP,
               "-fluid_model navier_stokes steps with the fixed -ts_dt %.17g, asked for %.17g",
               (double)stepper_.TimeStep(), (double)dt);
    PetscCall(stepper_.Step(f));
    PetscCall(VecCopy(stepper_.Velocity(), u));
    PetscFunctionReturn(0);
  }
  Vec StateVelocity() const override { return stepper_.Velocity(); }
  PetscErrorCode Destroy() override { return stepper_.Destroy(); }

private:
  NavierStokes stepper_;
};

const char *const ContactMobilityTypes[] = {"slip", "near_field", "ContactMobility",
                                            "CONTACT_MOBILITY_", nullptr};
const char *const MotorReactionTypes[] = {"absorb", "spread", "MotorReaction", "MOTOR_REACTION_",
                                          nullptr};

// -log_view stages of one coupling evaluation.
struct Stages {
  PetscLogStage loads = -1, spread = -1, fluid = -1, interpolate = -1;
};

PetscErrorCode GetStages(Stages &stages) {
  static Stages registered;
  static bool done = false;
  PetscFunctionBeginUser;
  if (!done) {
    PetscCall(PetscLogStageRegister("Rod loads", &registered.loads));
    PetscCall(PetscLogStageRegister("Spreading", &registered.spread));
    PetscCall(PetscLogStageRegister("Fluid solve", &registered.fluid));
    PetscCall(PetscLogStageRegister("Interpolation", &registered.interpolate));
    done = true;
  }
  stages = registered;
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode StokesModelCreate(const Grid &grid, const FluidParams &params,
                                 std::unique_ptr<FluidModel> &model) {
  auto m = std::make_unique<StokesModel>();
  PetscFunctionBeginUser;
  PetscCall(m->Create(grid, params));
  model = std::move(m);
  PetscFunctionReturn(0);
}

PetscErrorCode NavierStokesModelCreate(const Grid &grid, const FluidParams &params, PetscReal dt,
                                       std::unique_ptr<FluidModel> &model) {
  auto m = std::make_unique<NavierStokesModel>();
  PetscFunctionBeginUser;
  PetscCall(m->Create(grid, params, dt));
  model = std::move(m);
  PetscFunctionReturn(0);
}

PetscErrorCode CouplingParamsFromOptions(MPI_Comm comm, CouplingParams &params) {
  PetscEnum reaction = (PetscEnum)params.motor_reaction;
  PetscEnum contact = (PetscEnum)params.contact_mobility;
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Generalized IB coupling", "IB");
  PetscCall(PetscOptionsInt("-ib_kernel_width",
                            "Delta function width c = m h, m an integer >= 1 (eq. 24)",
                            "IBCoupling", params.kernel_width, &params.kernel_width, nullptr));
  PetscCall(PetscOptionsReal("-ib_alpha", "Translational slip drag alpha (g/(um s)), eq. 21",
                             "IBCoupling", params.alpha, &params.alpha, nullptr));
  PetscCall(PetscOptionsReal("-ib_beta", "Rotational slip drag beta (g um/s), eq. 23", "IBCoupling",
                             params.beta, &params.beta, nullptr));
  PetscCall(PetscOptionsEnum("-motor_reaction",
                             "Motor node loads: absorb (taken by the cell body) or spread",
                             "IBCoupling", MotorReactionTypes, reaction, &reaction, nullptr));
  PetscCall(PetscOptionsReal("-ib_repulsion_distance",
                             "Range D of the repulsion between rods (um), eq. 28", "IBCoupling",
                             params.repulsion.distance, &params.repulsion.distance, nullptr));
  PetscCall(PetscOptionsReal(
      "-ib_repulsion_stiffness", "Stiffness c_r of the repulsion between rods (g/s^2), eq. 28",
      "IBCoupling", params.repulsion.stiffness, &params.repulsion.stiffness, nullptr));
  PetscCall(PetscOptionsReal(
      "-ib_repulsion_jacobian_steps",
      "Rod pairs that close within this many steps at their current rate enter the implicit part "
      "of a split step with the repulsion's stiffness at contact (0: pairs in contact only)",
      "IBCoupling", params.repulsion.jacobian_steps, &params.repulsion.jacobian_steps, nullptr));
  PetscCall(PetscOptionsReal(
      "-ib_repulsion_jacobian_reach",
      "The pairs -ib_repulsion_jacobian_steps looks at: those closer than this many D",
      "IBCoupling", params.repulsion.jacobian_reach, &params.repulsion.jacobian_reach, nullptr));
  PetscCall(PetscOptionsReal("-ib_local_mobility_scale",
                             "Factor on the measured local mobility of the implicitly integrated "
                             "part (implicit TS types); larger is more stable, less accurate",
                             "IBCoupling", params.local_mobility_scale,
                             &params.local_mobility_scale, nullptr));
  PetscCall(PetscOptionsEnum(
      "-ib_contact_mobility",
      "What the implicit part of a split step moves the repulsion between rods by: slip (the "
      "slip law alone) or near_field (also the fluid's near-field mobility within the kernel)",
      "IBCoupling", ContactMobilityTypes, contact, &contact, nullptr));
  PetscOptionsEnd();
  params.motor_reaction = (MotorReaction)reaction;
  params.contact_mobility = (ContactMobility)contact;
  PetscCheck(params.kernel_width >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_kernel_width must be an integer >= 1, got %" PetscInt_FMT, params.kernel_width);
  PetscCheck(params.alpha > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_alpha must be positive (large means little slip), got %g", (double)params.alpha);
  PetscCheck(params.beta > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_beta must be positive (large means little slip), got %g", (double)params.beta);
  PetscCheck(params.repulsion.distance > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_repulsion_distance must be positive, got %g", params.repulsion.distance);
  PetscCheck(params.local_mobility_scale > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_local_mobility_scale must be positive, got %g",
             (double)params.local_mobility_scale);
  PetscCheck(params.repulsion.jacobian_steps >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_repulsion_jacobian_steps must be non-negative, got %g",
             params.repulsion.jacobian_steps);
  PetscCheck(params.repulsion.jacobian_reach >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_repulsion_jacobian_reach must be at least 1 (a multiple of D), got %g",
             params.repulsion.jacobian_reach);
  PetscCheck(params.repulsion.stiffness >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_repulsion_stiffness must be non-negative, got %g", params.repulsion.stiffness);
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
  PetscCall(DMCreateGlobalVector(grid.vec, &fb_));
  PetscCall(DMCreateGlobalVector(grid.vec, &u_));
  laws_.clear();
  RegisterLoadLaw(std::make_unique<ElasticLoadLaw>());
  if (rods.rods.size() >= 2) RegisterLoadLaw(std::make_unique<RepulsionLoadLaw>(params.repulsion));
  const size_t K = rods.rods.size();
  nodes_.resize(K), loads_.resize(K), velocities_.resize(K);
  for (size_t r = 0; r < K; ++r) {
    const PetscInt M = rods.rods[r].M;
    loads_[r].Resize(M);
    velocities_[r].V.resize(M);
    velocities_[r].Omega.resize(M);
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
    nodes[r].q[0] = rod.motor->Orientation(t);
  }
  loads.resize(nodes.size());
  for (size_t r = 0; r < nodes.size(); ++r) {
    loads[r].Resize(nodes[r].size());
    loads[r].SetZero();
  }
  for (auto &law : laws_) law->AddLoads(*rods_, t, nodes, loads);
}

void IBCoupling::LawLoads(double t, const std::vector<RodNodes> &nodes,
                          std::vector<RodLoads> &loads, std::vector<RodLoads> &between) {
  for (auto *l : {&loads, &between}) {
    l->resize(nodes.size());
    for (size_t r = 0; r < nodes.size(); ++r) {
      (*l)[r].Resize(nodes[r].size());
      (*l)[r].SetZero();
    }
  }
  for (auto &law : laws_) law->AddLoads(*rods_, t, nodes, law->BetweenRods() ? between : loads);
}

void IBCoupling::CrossRodJacobian(double t, PetscReal dt, const std::vector<RodNodes> &nodes,
                                  const std::vector<Eigen::Vector3d> *V,
                                  std::vector<CrossRodBlock> &blocks) {
  blocks.clear();
  for (auto &law : laws_) law->AddCrossRodJacobian(*rods_, t, nodes, V, dt, blocks);
}

PetscErrorCode IBCoupling::Evaluate(double t, PetscReal dt, std::vector<RodNodes> &nodes,
                                    std::vector<RodVelocities> &velocities) {
  Stages stages;
  PetscFunctionBeginUser;
  PetscCall(GetStages(stages));
  PetscCall(PetscLogStagePush(stages.loads));
  ComputeLoads(t, nodes, loads_);
  PetscCall(PetscLogStagePop());
  PetscCall(PetscLogStagePush(stages.spread));
  const bool spread_motor = params_.motor_reaction == MOTOR_REACTION_SPREAD;
  X_.clear(), f_.clear(), n_.clear();
  for (size_t r = 0; r < nodes.size(); ++r)
    for (size_t k = spread_motor ? 0 : 1; k < nodes[r].size(); ++k) {
      X_.push_back(nodes[r].X[k]);
      f_.push_back(loads_[r].f[k]);
      n_.push_back(loads_[r].n[k]);
    }
  PetscCall(transfer_.SpreadMeanFree(X_, f_, n_, fb_));
  PetscCall(PetscLogStagePop());
  PetscCall(PetscLogStagePush(stages.fluid));
  PetscCall(fluid_->Velocity(fb_, dt, u_));
  PetscCall(PetscLogStagePop());

  PetscCall(PetscLogStagePush(stages.interpolate));
  X_.clear();
  for (const auto &rod : nodes) X_.insert(X_.end(), rod.X.begin(), rod.X.end());
  PetscCall(transfer_.Interpolate(u_, X_, U_, W_));
  PetscCall(PetscLogStagePop());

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
    vel.Omega[0] = rod.motor->AngularVelocity(t);
  }
  velocities_ = velocities;
  PetscFunctionReturn(0);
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

PetscErrorCode IBCoupling::MeasureNearField(NearFieldMobility *m, PetscReal *fit_error) {
  const PetscReal reach = 2 * params_.kernel_width * grid_->h;
  const std::array<Eigen::Vector3d, 3> places = MeasurePlaces();
  const int n = 9; // radii i R / 8
  std::vector<double> rho(n), a(n, 0), c(n, 0);
  PetscFunctionBeginUser;
  for (int i = 0; i < n; ++i) rho[i] = reach * i / (n - 1);
  for (const Eigen::Vector3d &x0 : places)
    for (int dir = 0; dir < 3; ++dir) {
      // A unit force at x0 along dir; probes at x0 +- rho_i e_d in each direction d.
      std::vector<Eigen::Vector3d> probes;
      for (int i = 0; i < n; ++i)
        for (int d = 0; d < 3; ++d)
          for (int sign : {-1, 1}) probes.push_back(x0 + sign * rho[i] * Eigen::Vector3d::Unit(d));
      // Every probe's velocity.
      const auto all = [&] {
        std::vector<double> v;
        for (const Eigen::Vector3d &u : U_) v.insert(v.end(), u.data(), u.data() + 3);
        return v;
      };
      PetscCall(SettledResponse({x0}, {Eigen::Vector3d::Unit(dir)}, {Eigen::Vector3d::Zero()},
                                probes, all));
      for (int i = 0, p = 0; i < n; ++i)
        for (int d = 0; d < 3; ++d)
          for (int sign = 0; sign < 2; ++sign, ++p) {
            // Along the force: c; normal to it: a (two directions of the three).
            const double w = 1.0 / (2 * places.size() * 3);
            if (d == dir)
              c[i] += w * U_[p][dir];
            else
              a[i] += w / 2 * U_[p][dir];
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
