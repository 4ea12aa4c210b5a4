// A whole flagella run: fluid grid, fluid model, rods, IB coupling, time stepping, output.
//
// The Lagrangian state (rod.hpp) is integrated by a PETSc TS, every rank holding the whole
// state. The right-hand side depends on -fluid_model:
//   stokes         dY/dt = G(t, Y) of the IB coupling (coupling.hpp), any TS type;
//   navier_stokes  the paper's scheme: forces at X^n, one fluid step, interpolate u^{n+1} at
//                  X^n, move the rods; this is -ts_type euler with the fluid step inside the
//                  right-hand side (so no other TS type is accepted);
//   none           the local drag model (rod_drag.hpp), no grid.
// Explicit TS types (euler, rk, ssp) integrate G as it is. Every other type integrates the
// split G = L + (G - L): F(t, Y, Ydot) = Ydot - L(t, Y) is the implicit part (IFunction, with
// the coloring Jacobian of L) and G - L the explicit one (RHSFunction). L is the local part
// of the coupling: each node moves under its own loads through the slip law plus the local
// mobility of the fluid (IBCoupling::LocalMobility, times -ib_local_mobility_scale), which
// holds the stiff modes, and under the loads between rods (repulsion) through the slip and,
// with -ib_contact_mobility near_field, the fluid's near field (near_field.hpp); the rest of
// the hydrodynamic interaction between nodes stays in G - L. L's Jacobian is the coloring's
// within each rod plus the analytic blocks of the repulsion and its near field; these list
// the pairs of nodes in contact and those that close within -ib_repulsion_jacobian_steps
// steps at their current rate, at the stiffness they take on at contact (repulsion.hpp): in
// a bundle the nodes sit at the edge of the repulsion's range, and a step that closes a
// contact its Jacobian does not hold meets the spring explicitly
// (postprocess/SPEED_ACCURACY.md section 5). So
// IMEX types (-ts_type rosw: linearly implicit, one fluid solve per stage; -ts_type arkimex)
// step far beyond the explicit limit, and fully implicit types (beuler, bdf, theta) solve
// for all of G by Newton with the Jacobian of L (add -snes_mf_operator for Jacobian-free
// Newton-Krylov with L as the preconditioner). With no fluid, L is all of G.
// After each step the quaternions are renormalized and the motor nodes imposed; a step that
// produces a non-finite value, or a strain above -max_strain, stops the run.
#pragma once

#include "coupling.hpp"
#include "markers.hpp"
#include "rod_drag.hpp"
#include "vtk_output.hpp"

#include <petscts.h>

#include <memory>
#include <string>

namespace flagella {

enum FluidModelType { FLUID_MODEL_STOKES, FLUID_MODEL_NAVIER_STOKES, FLUID_MODEL_NONE };

struct SimulationParams {
  FluidModelType model = FLUID_MODEL_STOKES;
  PetscInt rods = 1;
  std::string output_dir = "output";
  PetscReal output_interval = 1e-3; // simulated s between outputs
  PetscReal max_strain = 0.05;
  PetscReal checkpoint_interval = 0; // simulated s between checkpoints; 0: none
  PetscBool output_fluid = PETSC_FALSE;
  std::string restart; // checkpoint file to continue from
  PetscBool allow_unused = PETSC_FALSE;
};

class Simulation {
public:
  // Reads every option, validates it, and builds the run (no output is written yet).
  PetscErrorCode Setup(MPI_Comm comm);
  // Integrates to -ts_max_time, writing output. Returns 0 also when the run stopped on an
  // instability; Stopped() then tells why.
  PetscErrorCode Run();
  PetscErrorCode Destroy();

  bool Stopped() const { return !stop_reason_.empty(); }
  const std::string &StopReason() const { return stop_reason_; }
  const RodSet &Rods() const { return rods_; }
  Vec State() const { return Y_; }
  TS Stepper() const { return ts_; }
  IBCoupling &Coupling() { return coupling_; }
  const SimulationParams &Params() const { return params_; }

private:
  static PetscErrorCode RHSFunction(TS ts, PetscReal t, Vec Y, Vec Ydot, void *ctx);
  static PetscErrorCode LocalRate(void *ctx, PetscReal t, Vec Y, Vec L);
  static PetscErrorCode OwnRate(void *ctx, PetscReal t, Vec Y, Vec L);
  PetscErrorCode Rate(PetscReal t, Vec Y, Vec L, bool between);
  static PetscErrorCode SplitRate(void *ctx, PetscReal t, Vec Y, Vec L);
  void FlattenContact();
  PetscErrorCode AddNearFieldJacobian(PetscReal t, Mat B);
  bool IsMotorNode(PetscInt k) const;
  static PetscErrorCode IFunction(TS ts, PetscReal t, Vec Y, Vec Ydot, Vec F, void *ctx);
  static PetscErrorCode IJacobian(TS ts, PetscReal t, Vec Y, Vec Ydot, PetscReal shift, Mat A,
                                  Mat B, void *ctx);
  static PetscErrorCode PostStep(TS ts);
  static PetscErrorCode Monitor(TS ts, PetscInt step, PetscReal t, Vec Y, void *ctx);
  PetscErrorCode ReadOptions();
  PetscErrorCode SetupRods();
  PetscErrorCode SetupTimeStepper();
  PetscErrorCode SetupFluid();
  PetscErrorCode SetupLocalMobility();
  PetscErrorCode SetupMarkers();
  PetscErrorCode OpenOutput();
  PetscErrorCode CheckUnusedOptions();
  PetscErrorCode WriteOutput(PetscInt step, PetscReal t, Vec Y);
  PetscErrorCode WriteRodFiles(PetscInt step, PetscReal t);
  PetscErrorCode WriteDiagnostics(PetscInt step, PetscReal t);
  PetscErrorCode CheckState(PetscInt step, PetscReal t, Vec Y);
  PetscErrorCode MoveMarkers(PetscReal t, PetscReal dt);
  static PetscErrorCode PreStep(TS ts);
  // HDF5 checkpoints (simulation_checkpoint.cpp).
  PetscErrorCode WriteCheckpoint(PetscInt step, PetscReal t, PetscReal dt, Vec Y);
  PetscErrorCode ReadCheckpoint(const std::string &path);
  PetscErrorCode RestoreOutputIndex(PetscInt step, PetscReal t);

  MPI_Comm comm_ = MPI_COMM_NULL;
  PetscMPIInt rank_ = 0;
  SimulationParams params_;
  std::array<PetscReal, 3> box_length_{}; // from -domain_length, also without a grid
  Grid grid_;
  bool have_grid_ = false;
  FluidParams fluid_params_;
  std::unique_ptr<FluidModel> fluid_;
  RodSet rods_;
  CouplingParams coupling_params_;
  IBCoupling coupling_;
  LocalDrag drag_;
  LocalDragProblem drag_problem_; // the Jacobian of L
  bool split_ = false;            // G = (G - L) explicit + L implicit
  Vec local_rate_ = nullptr;      // L(t, Y), scratch
  std::vector<RodNodes> local_nodes_;
  std::vector<RodLoads> local_loads_, between_loads_;
  std::vector<CrossRodBlock> cross_blocks_;
  // The near-field mobility of the loads between rods in L (none: radius 0), and its scratch.
  NearFieldMobility near_field_;
  std::vector<Eigen::Vector3d> contact_X_, contact_f_, contact_V_, node_velocity_;
  std::vector<CrossRodBlock> near_sources_, near_blocks_;
  Mat jacobian_ = nullptr; // shift I - dL/dY, with the blocks between rods
  std::vector<PetscScalar> jacobian_row_;
  TS ts_ = nullptr;
  Vec Y_ = nullptr;
  TimeSeriesIndex rods_series_{""}, markers_series_{""}, fluid_series_{""};
  // Tracer markers (markers.hpp): positions, seeding times, and the next seeding to do.
  PetscBool markers_enabled_ = PETSC_FALSE;
  MarkerSeeding seeding_;
  std::vector<Eigen::Vector3d> markers_X_, markers_U_;
  std::vector<double> markers_seed_time_;
  size_t next_seeding_ = 0; // index into seeding_.times
  PetscReal next_output_ = 0, next_checkpoint_ = 0;
  // The state before the current step, kept so that a run stopped by an instability can
  // checkpoint its last good state.
  Vec Y_prev_ = nullptr;
  PetscReal t_prev_ = 0, dt_prev_ = 0;
  PetscInt step_prev_ = 0;
  std::string stop_reason_;
  PetscBool help_only_ = PETSC_FALSE;
  // Wall clock and step of the first monitored step (0, or the step of a -restart).
  double wall_start_ = 0, wall_last_progress_ = 0;
  PetscInt step_start_ = -1;
  double max_strain_ = 0; // of the last step, over all rods
  std::vector<RodNodes> nodes_;
  std::vector<RodLoads> loads_;
  std::vector<RodVelocities> velocities_;
  std::vector<double> tip_phase_; // unwrapped, per pair
  FILE *rods_csv_ = nullptr, *pairs_csv_ = nullptr;
};

} // namespace flagella
