// The generalized IB coupling of rods and fluid (Lim & Peskin 2012, eq. 20-23; DESIGN.md
// sections 5-6).
//
// At time t, for rod configurations (X_k, D_k):
//   loads      f_k, n_k = sum over the registered load laws (elastic, repulsion, ...)
//   spread     f^b = S(f, n) over the nodes that spread (every node, or all but the motor
//              nodes with -ib_motor_reaction absorb), minus its mean (a periodic box carries no
//              net force; with `absorb` this is the thrust of a periodic array of tethered
//              flagella)
//   fluid      u from f^b (Stokes: instantaneous; Navier-Stokes: one step of its own state)
//   interpolate U_k, W_k from u (eq. 21-22)
//   slip       dX_k/dt = U_k + f_k / (alpha ds)                               (eq. 21)
//              omega_k = W_k + (n_k . D3_k) D3_k / (beta ds)                   (eq. 23)
//   motor      dX_0/dt = 0, omega_0 = the motor's angular velocity (eq. 5-8), or for a
//              load-dependent law the rate of motor.hpp about the axis
// with f_k, n_k the total loads the rod applies to the fluid (it moves in the direction it
// pushes). Quaternions follow q' = 1/2 (0, omega) q.
#pragma once

#include "fluid/fluid_model.hpp"
#include "ib/ib_transfer.hpp"
#include "ib/load_laws.hpp"
#include "ib/near_field.hpp"
#include "rod/rod.hpp"

#include <array>
#include <functional>
#include <memory>
#include <vector>

namespace flagella {

enum MotorReaction { MOTOR_REACTION_ABSORB, MOTOR_REACTION_SPREAD };

struct CouplingParams {
  PetscInt kernel_width = 1; // m: delta width c = m h
  PetscReal alpha = 2e-4;    // translational slip drag (g/(um s))
  PetscReal beta = 2e-4;     // rotational slip drag (g um/s)
  MotorReaction motor_reaction = MOTOR_REACTION_ABSORB;
};

// Reads -ib_kernel_width (in [1, 8]), -ib_alpha, -ib_beta (> 0) and -ib_motor_reaction (errors
// name option and value). The load laws read their own options (load_laws.hpp).
PetscErrorCode CouplingParamsFromOptions(MPI_Comm comm, CouplingParams &params);

// Rod node velocities, per rod.
struct RodVelocities {
  std::vector<Eigen::Vector3d> V;     // dX/dt (um/s)
  std::vector<Eigen::Vector3d> Omega; // triad angular velocity (rad/s)
};

class IBCoupling {
public:
  // The coupling keeps pointers to grid, rods and fluid, which must outlive it. It has no load
  // laws until they are registered.
  PetscErrorCode Setup(const Grid &grid, const RodSet &rods, const CouplingParams &params,
                       FluidModel *fluid);
  PetscErrorCode Destroy();
  void RegisterLoadLaw(std::unique_ptr<LoadLaw> law) { laws_.push_back(std::move(law)); }
  // Lets every law with a state update it from the nodes at the end of an accepted step.
  void AcceptStep(const std::vector<RodNodes> &nodes);
  // The largest range of the laws that act BetweenRods (0: none).
  double ContactRange() const;

  // Loads of every registered law at time t (motor nodes set from their motors first: the
  // prescribed triad, or the state's angle about the axis).
  void ComputeLoads(double t, std::vector<RodNodes> &nodes, std::vector<RodLoads> &loads);
  // The same for the nodes as they are (the motor nodes too), the loads of the laws that act
  // BetweenRods in `between` and the others in `loads`; with with_between = false the laws
  // that act BetweenRods are skipped (between is zero).
  void LawLoads(double t, const std::vector<RodNodes> &nodes, std::vector<RodLoads> &loads,
                std::vector<RodLoads> &between, bool with_between = true);
  // The blocks of every law's AddCrossRodJacobian (blocks is overwritten), with the node
  // velocities V (over all rods in order, or null) and the step dt.
  void CrossRodJacobian(double t, PetscReal dt, const std::vector<RodNodes> &nodes,
                        const std::vector<Eigen::Vector3d> *V, std::vector<CrossRodBlock> &blocks);
  // The whole coupling at time t over a fluid step dt (see the file comment). `nodes` is
  // updated to have its motor nodes at their prescribed state.
  PetscErrorCode Evaluate(double t, PetscReal dt, std::vector<RodNodes> &nodes,
                          std::vector<RodVelocities> &velocities);
  // The local mobility of a rod node at spacing ds: the velocity m_t at a node of a straight
  // line of nodes (spacing ds, every node within two kernel radii of it) that all apply the
  // same unit force, and the angular velocity m_r when they all apply a unit torque (eq. 20-22
  // without slip), averaged over the three directions and three places in a cell. These are
  // the largest mobilities of loads that vary on the node scale, the scale of the stiff modes.
  // Needs a fluid without state (Stokes).
  PetscErrorCode LocalMobility(PetscReal ds, PetscReal *m_t, PetscReal *m_r);
  // The near-field mobility M(r) of one point force within the kernel's reach 2 m h
  // (near_field.hpp), averaged over three places in a cell and the three directions, and the
  // largest deviation of its fit relative to M(0). Needs a fluid without state (Stokes).
  // With rotation, of a point torque: the fluid's angular velocity at x + r, which has the
  // same form a I + b r r^T by symmetry, fitted the same way.
  PetscErrorCode MeasureNearField(NearFieldMobility *m, PetscReal *fit_error,
                                  bool rotation = false);
  // Ydot = G(t, Y) for the state Vec of rod.hpp: the Stokes model's ODE, or with a fluid
  // that has state, the velocities after its step dt from t.
  PetscErrorCode RHS(PetscReal t, PetscReal dt, Vec Y, Vec Ydot);

  // The last evaluation's fields and loads, for output and diagnostics.
  Vec BodyForce() const { return fb_; }
  Vec FluidVelocity() const { return u_; }
  const std::vector<RodLoads> &Loads() const { return loads_; }
  const std::vector<RodVelocities> &Velocities() const { return velocities_; }
  const CouplingParams &Params() const { return params_; }
  FluidModel *Fluid() const { return fluid_; }

private:
  // The stages of Evaluate.
  void GatherSpreadLoads(const std::vector<RodNodes> &nodes);
  PetscErrorCode InterpolateAtNodes(const std::vector<RodNodes> &nodes);
  void SlipAndMotor(double t, const std::vector<RodNodes> &nodes,
                    std::vector<RodVelocities> &velocities) const;
  std::array<Eigen::Vector3d, 3> MeasurePlaces() const;
  // Spreads the loads f, n at X and solves the fluid from rest, repeating the solve from its
  // own result until the values `watched` reads from U_, W_ (interpolated at the probes)
  // change by at most 1e-8 of their largest. Needs a fluid without state (Stokes).
  PetscErrorCode SettledResponse(const std::vector<Eigen::Vector3d> &X,
                                 const std::vector<Eigen::Vector3d> &f,
                                 const std::vector<Eigen::Vector3d> &n,
                                 const std::vector<Eigen::Vector3d> &probes,
                                 const std::function<std::vector<double>()> &watched);
  const Grid *grid_ = nullptr;
  const RodSet *rods_ = nullptr;
  CouplingParams params_;
  FluidModel *fluid_ = nullptr;
  IBTransfer transfer_;
  std::vector<std::unique_ptr<LoadLaw>> laws_;
  Vec fb_ = nullptr, u_ = nullptr;
  // Scratch, kept between calls so no step allocates.
  std::vector<RodNodes> nodes_;
  std::vector<RodLoads> loads_;
  std::vector<RodVelocities> velocities_;
  std::vector<Eigen::Vector3d> X_, f_, n_, U_, W_;
};

} // namespace flagella
