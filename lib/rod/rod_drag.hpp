// Local (free-draining) drag model of the rods, `-fluid_model none`: no fluid, each node
// moves in the direction of the load it applies to its surroundings (the slip law of eq. 21
// and 23 / DESIGN.md section 6 with the fluid at rest and an isotropic rotational drag):
//   dX_k/dt = f_k / (zeta_t ds),   omega_k = n_k / (zeta_r ds),   q_k' = 1/2 (0, omega_k) q_k
// with f_k, n_k the loads of every load law (here: elastic, rod_kernels.hpp) and omega_k the
// world-frame angular velocity of triad k. The motor node follows its motor (eq. 5-8):
// dX_0/dt = 0, q_0' = 1/2 (0, Omega_motor(t)) q_0 (a load-dependent motor: the rate of
// motor.hpp with zeta = zeta_r ds), and after every step the quaternions are renormalized and
// node 0 is set exactly to the motor state.
//
// Options:
//   -drag_translational  zeta_t, drag per unit length (g/(um s))      default 2e-4
//   -drag_rotational     zeta_r, drag per unit length (g um/s)        default 2e-4
// (the defaults are the paper's slip coefficients alpha, beta of Table I).
#pragma once

#include "rod/rod.hpp"

#include <petscts.h>

namespace flagella {

struct LocalDrag {
  PetscReal zeta_t = 2e-4; // g/(um s)
  PetscReal zeta_r = 2e-4; // g um/s
  // The local part of the IB coupling (coupling.hpp) is this model with zeta = the slip drags,
  // the rotational drag acting on the twist moment n.D3 only (eq. 23), and the local mobility
  // of the fluid (IBCoupling::LocalMobility) added:
  //   dX_k/dt = f_k (1/(zeta_t ds) + m_t),  omega_k = (n_k.D3) D3/(zeta_r ds) + m_r n_k.
  // Its load-dependent motor nodes turn against node 1 at rest (node 1's rate, which holds the
  // fluid's, stays in the explicit part), so that a motor node's rate depends on nodes 0 and 1
  // only, as the Jacobian's pattern has it.
  bool axial_rotation = false;
  PetscReal mobility_t = 0; // m_t (um/(g s))
  PetscReal mobility_r = 0; // m_r (1/(g um s))
};

PetscErrorCode LocalDragFromOptions(MPI_Comm comm, LocalDrag &drag);

// Ydot = G(t, Y) of the drag model for the state layout of rod.hpp.
PetscErrorCode LocalDragRHS(const RodSet &rods, const LocalDrag &drag, PetscReal t, Vec Y,
                            Vec Ydot);
// Ydot from given loads of every node of `nodes` (the mapping of the file comment, with the
// motor nodes following their motors). The forces of `slip_only`, if given, add
// f_k / (zeta_t ds) to dX_k/dt (no mobility_t).
PetscErrorCode LocalDragRates(const RodSet &rods, const LocalDrag &drag, PetscReal t,
                              const std::vector<RodNodes> &nodes,
                              const std::vector<RodLoads> &loads, Vec Ydot,
                              const std::vector<RodLoads> *slip_only = nullptr);

// omega_k of a node that is not a motor node under the torque n (the mapping of LocalDrag).
Eigen::Vector3d NodeAngularVelocity(const LocalDrag &drag, PetscReal ds,
                                    const Eigen::Quaterniond &q, const Eigen::Vector3d &n);

// What a TS needs for the drag model; it must outlive the TS it is set on.
struct LocalDragProblem {
  const RodSet *rods = nullptr;
  const LocalDrag *drag = nullptr;
  // The function whose Jacobian is computed: LocalDragRHS if null, else function(context, t,
  // Y, G), e.g. the drag mapping of loads that include other laws than the elastic one.
  PetscErrorCode (*function)(void *context, PetscReal t, Vec Y, Vec G) = nullptr;
  void *context = nullptr;
  PetscReal t = 0;             // time at which the coloring Jacobian evaluates G
  Mat J = nullptr;             // block-tridiagonal Jacobian of G
  MatFDColoring fdc = nullptr; // its finite-difference coloring
};

// Creates problem.J (block-tridiagonal pattern: 7x7 blocks, node k couples to k-1..k+1, and
// a load-dependent motor node to node 2 too, within a rod) and its finite-difference coloring
// on `comm`. The rods share its 21 colours, so the function must not couple rods (loads
// between rods are left out of it): J is the within-rod part of the Jacobian, at 21
// evaluations of the function whatever the number of rods.
PetscErrorCode LocalDragCreateJacobian(MPI_Comm comm, LocalDragProblem &problem);
// B <- dG/dY at (t, Y) by the coloring; B has the pattern of problem.J.
PetscErrorCode LocalDragComputeJacobian(LocalDragProblem &problem, PetscReal t, Vec Y, Mat B);
// Sets on `ts` the RHS Jacobian of G (LocalDragCreateJacobian, LocalDragComputeJacobian),
// used by implicit types.
PetscErrorCode LocalDragSetRHSJacobian(TS ts, LocalDragProblem &problem);
// Sets on `ts` (application context = problem): the RHS G, LocalDragSetRHSJacobian and
// LocalDragPostStep. Type, steps and TSSetFromOptions are left to the caller.
PetscErrorCode LocalDragSetUpTS(TS ts, LocalDragProblem &problem);
// The post-step hook: renormalizes the quaternions and imposes the motor nodes at the TS time.
PetscErrorCode LocalDragPostStep(TS ts);
PetscErrorCode LocalDragProblemDestroy(LocalDragProblem &problem);

// Integrates the drag model from time 0 to -ts_max_time, starting from and overwriting Y.
// Creates a TS on Y's communicator, LocalDragSetUpTS, then TSSetFromOptions (with `prefix`,
// which may be null), so every -ts_*, -snes_*, -ksp_*, -pc_* flag applies.
// Defaults: -ts_type bdf (order 2) -ts_adapt_type basic -ts_rtol 1e-3 -ts_atol 1e-5
// -ts_dt 1e-4 -ts_max_time 1 -ts_exact_final_time matchstep -ts_max_snes_failures -1 (a failed
// Newton solve retries with a smaller step). The elastic modes are stiff (stretch and shear
// relax in ~zeta ds^2/b ~ 1e-7 s, the whole rod in ~10 s at the default drag), so implicit
// types with the coloring Jacobian are the practical choice; explicit types work with
// dt < ~1e-7 s.
// Caveat: the double-well twist moment jumps at D1'.D2 = 0 (the cusp of eq. 11), so Newton
// fails from an exactly untwisted rod; start double-well relaxations from a twisted state.
// Returns the final time and the number of steps taken if the pointers are not null.
PetscErrorCode RodRelax(const RodSet &rods, const LocalDrag &drag, Vec Y, const char *prefix,
                        PetscReal *final_time, PetscInt *steps);

} // namespace flagella
