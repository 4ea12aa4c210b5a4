// Checkpoints of a run: one HDF5 file per checkpoint (PETSc's HDF5 viewer), holding
//   /rods              the Lagrangian state Vec (rod.hpp layout), written by rank 0
//   /tip_phase         the unwrapped tip phase of every pair (when there are two or more rods)
//   /motor_angle       the unwrapped motor angle of every rod (rad)
//   /fluid_velocity    the face velocity of a fluid model that carries one (Navier-Stokes)
//   /contact_forces    the force each pair of nodes in contact carries over between steps
//                      under -ib_contact_treatment constraint: k, l, lambda per pair (node
//                      indices over all rods in order)
//   /markers           the tracer markers' positions x0,y0,z0,x1,... (when there are markers)
//   /marker_seed_time  their seeding times
//   /rod_parameters    per rod: length, a1, a2, a3, b1, b2, b3, kappa1, kappa2, tau (signed)
//   /hook_parameters   per rod: hook segments, hook_a1, hook_a2
//   attributes of /rods: time, step, dt, next_output, next_checkpoint, rod_count, nodes,
//   markers, marker_seedings, grid_n0, grid_n1, grid_n2 (0 without a grid), domain_length0..2
//   (um), fluid_model (the FluidModelType), contact_pairs, and options (the resolved options
//   database as text)
// Checkpoints written before domain_length, fluid_model, contact_pairs, /rod_parameters,
// /hook_parameters and /motor_angle existed are read with those unknown (domain_length 0,
// fluid_model -1, contact_pairs 0, the others empty).
// A checkpoint is written as <path>.tmp and renamed when complete, so a crash or a full disk
// ("no space left writing PATH") never leaves a truncated checkpoint under its final name.
#pragma once

#include <petscvec.h>

#include <array>
#include <string>
#include <vector>

namespace flagella {

struct Checkpoint {
  // The header: the attributes.
  PetscReal time = 0, dt = 0, next_output = 0, next_checkpoint = 0;
  PetscInt step = 0, rod_count = 0, nodes = 0, markers = 0, marker_seedings = 0;
  std::array<PetscInt, 3> grid_n{};
  std::array<PetscReal, 3> domain_length{};
  PetscInt fluid_model = -1;
  PetscInt contact_pairs = 0;
  static constexpr int kRodParameters = 10, kHookParameters = 3;
  // The data, on every rank.
  std::vector<PetscScalar> state, tip_phase, marker_positions, marker_seed_time, rod_parameters,
      hook_parameters, motor_angle, contact_forces;
  Vec fluid_velocity = nullptr; // written, or read into, when not null (not owned)
};

PetscErrorCode CheckpointWrite(MPI_Comm comm, const std::string &path, const Checkpoint &c);
// The header of the checkpoint at path. The errors say "-restart PATH: cannot read the file",
// "PATH is a directory", or "checkpoint is truncated or not a flagella checkpoint" (also of
// CheckpointReadData), not HDF5's words.
PetscErrorCode CheckpointReadHeader(MPI_Comm comm, const std::string &path, Checkpoint &c);
// The data of the checkpoint at path, the sizes given by c's state and header: state.size()
// values of /rods, tip_phase.size() of /tip_phase, motor_angle.size() of /motor_angle (emptied
// if the file has none), and the contact forces and markers of the header.
PetscErrorCode CheckpointReadData(MPI_Comm comm, const std::string &path, Checkpoint &c);

} // namespace flagella
