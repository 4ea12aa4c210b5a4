// Rods as PETSc objects: parameters from the options database and the Lagrangian state Vec.
//
// Lagrangian state layout (defined here and only here). One Vec holds every node of every
// rod, rod after rod; rod r occupies nodes offset[r] .. offset[r+1]-1 and its first node is
// the motor node (s = 0). Node j (global node index) occupies 7 consecutive scalars:
//   Y[7j+0 .. 7j+2] = X = (x, y, z)          position (um)
//   Y[7j+3 .. 7j+6] = q = (w, x, y, z)       unit quaternion; its rotation matrix has the
//                                            columns D1, D2, D3 (rod_kernels.hpp)
// The Vec is created on a communicator of one rank (each rank of the IB coupling holds its
// own redundant copy); the copy functions below check that the Vec is whole on this rank.
//
// Options (all are read per rod with prefix rod<i>_, i = 0..K-1, defaulting to the value
// given with prefix rod_, defaulting to the paper's Table I):
//   -rod_length        arc length of the straight reference rod (um)             6
//   -rod_ds            Lagrangian spacing (um)                                   h/2
//                      The rod has M = round(length/ds) + 1 nodes and the spacing actually
//                      used is length/(M-1) (so the length is exact; for the paper's h/2 =
//                      0.0390625 um and 6 um, M = 155 and ds = 0.038961 um). M >= 3.
//   -rod_a1, -rod_a2   bending moduli (g um^3/s^2)                              3.5e-3
//   -rod_a3            twist modulus (g um^3/s^2)                               3.5e-3
//   -rod_b1, -rod_b2   shear moduli (g um/s^2)                                  0.8
//   -rod_b3            stretch modulus (g um/s^2)                               0.8
//   -rod_kappa1        intrinsic curvature about D1 (1/um)                      1.3057
//   -rod_kappa2        intrinsic curvature about D2 (1/um)                      0
//   -rod_tau           intrinsic twist magnitude (1/um), >= 0                   2.1475
//   -rod_handedness    left | right: the sign of tau (left = negative)          left
//   -rod_twist_energy  standard | double_well (eq. 11)                          standard
//   -rod_motor_position x,y,z   motor node X0 (um)                              0,0,0
//   -rod_motor_axis     x,y,z   direction D3 of the motor, normalized           0,0,1
//   -rod_motor_law     rate | torque | curve (motor.hpp)                         rate
//   -rod_motor_frequency        rate law: rate (Hz), + = CCW seen from the free end  100
//   -rod_motor_torque           torque law: torque (g um^2/s^2), + = CCW         (required)
//   -rod_motor_stall_torque     curve law: torque up to the knee (g um^2/s^2)    (required)
//   -rod_motor_knee_frequency   curve law: end of the plateau (Hz)               0
//   -rod_motor_zero_load_frequency  curve law: speed of zero torque (Hz)         (required)
//   -rod_motor_direction        curve law: ccw | cw                              ccw
//   -rod_hook_length   flexible hook at the motor (um), whole segments, >= 1   0 (none)
//   -rod_hook_a1, -rod_hook_a2  the hook's bending moduli (g um^3/s^2)         the rod's a1, a2
// A load-dependent motor's angle is the state of its motor node (q_0 turns about the axis).
#pragma once

#include "rod/motor.hpp"
#include "rod/rod_kernels.hpp"

#include <algorithm>
#include <petscvec.h>

#include <memory>
#include <vector>

namespace flagella {

// One rod's resolved, validated parameters.
struct RodParams {
  RodMaterial material;
  PetscReal length = 6; // um
  PetscReal ds = 0;     // um, = length/(M-1)
  PetscInt M = 0;       // number of nodes
  Eigen::Vector3d motor_position = Eigen::Vector3d::Zero();
  std::shared_ptr<const Motor> motor;
};

struct RodSet {
  std::vector<RodParams> rods;
  std::vector<PetscInt> offset; // first global node of each rod; offset.back() = total nodes
  PetscInt NumNodes() const { return offset.empty() ? 0 : offset.back(); }
  // The rod of global node k, and whether k is a rod's first node (its motor node).
  std::size_t RodOf(PetscInt k) const {
    return std::upper_bound(offset.begin(), offset.end() - 1, k) - offset.begin() - 1;
  }
  bool IsMotorNode(PetscInt k) const {
    return std::binary_search(offset.begin(), offset.end() - 1, k);
  }
};

constexpr PetscInt kRodNodeDof = 7;

// Reads and validates the parameters of K rods (see the option list above). h is the fluid
// grid spacing (um), which sets the default ds = h/2. Errors name the option and value.
PetscErrorCode RodSetFromOptions(MPI_Comm comm, PetscInt K, PetscReal h, RodSet &rods);
// Builds the offsets from rods.rods[r].M (for callers that fill RodParams themselves).
void RodSetFinalize(RodSet &rods);
// Prints the resolved parameters of every rod.
PetscErrorCode RodSetView(const RodSet &rods, PetscViewer viewer);

// Creates the state Vec (7 scalars per node) on a one-rank communicator.
PetscErrorCode RodStateCreate(MPI_Comm comm, const RodSet &rods, Vec *Y);
// Straight untwisted rods along the motor axes: X_k = X0 + k ds axis, every triad = the
// motor triad at time t (eq. 1-4 for the default axis).
PetscErrorCode RodStateSetInitial(const RodSet &rods, PetscReal t, Vec Y);
// Copies between the Vec and per-rod Eigen arrays (quaternions are copied as stored).
PetscErrorCode RodStateGetNodes(const RodSet &rods, Vec Y, std::vector<RodNodes> &nodes);
PetscErrorCode RodStateSetNodes(const RodSet &rods, const std::vector<RodNodes> &nodes, Vec Y);
// Renormalizes every quaternion and puts each motor node exactly at its position and
// orientation at time t (a load-dependent motor keeps its angle, exactly about its axis).
PetscErrorCode RodStateNormalizeAndImposeMotors(const RodSet &rods, PetscReal t, Vec Y);

} // namespace flagella
