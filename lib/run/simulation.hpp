// A whole flagella run: fluid grid, fluid model, rods, IB coupling, time stepping, output.
//
// The Lagrangian state (rod.hpp) is integrated by a PETSc TS, every rank holding the whole
// state. The right-hand side depends on -fluid_model:
//   stokes         dY/dt = G(t, Y) of the IB coupling (coupling.hpp), any TS type;
//   navier_stokes  the paper's scheme: forces at X^n, one fluid step, interpolate u^{n+1} at
//                  X^n, move the rods; this is -ts_type euler with the fluid step inside the
//                  right-hand side (so no other TS type is accepted);
//   none           the local drag model (rod_drag.hpp), no grid.
// Explicit TS types (euler, rk, ssp) integrate G as it is. Every other type, with a fluid that
// is instantaneous (Stokes) or none, integrates the split G = L + (G - L) of implicit_split.hpp:
// L, the local part of the coupling that holds the stiff modes and the contacts between rods,
// implicitly (IFunction, IJacobian), G - L explicitly (RHSFunction). So IMEX types (-ts_type
// rosw: linearly implicit, one fluid solve per stage; -ts_type arkimex) step far beyond the
// explicit limit, and fully implicit types (beuler, bdf, theta) solve for all of G by Newton
// with the Jacobian of L (add -snes_mf_operator for Jacobian-free Newton-Krylov with L as the
// preconditioner), and -ts_type mri (multirate.hpp) solves the fluid twice per step and
// integrates L in substeps under G - L frozen. With no fluid, L is all of G.
// After each step the quaternions are renormalized and the motor nodes imposed; a step that
// produces a non-finite value, or a strain above -max_strain, stops the run with the checkpoint
// of its last stable state. SIGTERM or SIGINT stops it after the step in progress with the
// checkpoint of that step (a second signal kills it). A run that finishes writes its final
// state if that is not an output time, and every run ends with a summary on stdout and in
// status.json.
#pragma once

#include "ib/coupling.hpp"
#include "run/implicit_split.hpp"
#include "run/markers.hpp"
#include "run/run_output.hpp"

#include <petscts.h>

#include <memory>
#include <string>

namespace flagella {

struct SimulationParams {
  PetscInt rods = 1;
  std::string output_dir = "output";
  PetscReal output_interval = 1e-3; // simulated s between outputs
  PetscReal max_strain = 0.05;
  PetscReal checkpoint_interval = 0; // simulated s between checkpoints; 0: none
  PetscInt checkpoint_keep = 0;      // checkpoints kept in output_dir, the latest; 0: all
  PetscBool output_fluid = PETSC_FALSE;
  std::string restart; // checkpoint file to continue from
  PetscBool allow_unused = PETSC_FALSE;
  PetscBool allow_initial_contact =
      PETSC_FALSE; // rods may start closer than the repulsion distance
  // The TS tolerances of a step that starts with rods in contact; 0: -ts_rtol, -ts_atol.
  PetscReal contact_rtol = 0, contact_atol = 0;
};

class Simulation {
public:
  // Reads every option, validates it, and builds the run (no output is written yet).
  PetscErrorCode Setup(MPI_Comm comm);
  // Integrates to -ts_max_time, writing output. Returns 0 also when the run stopped on an
  // instability or a signal; Stopped() then tells why.
  PetscErrorCode Run();
  PetscErrorCode Destroy();

  bool Stopped() const { return !stop_reason_.empty(); }
  // The program's exit code: 0 finished, 2 stopped as unstable, 128 + the signal interrupted.
  int ExitCode() const { return signal_ ? 128 + signal_ : Stopped() ? 2 : 0; }
  const std::string &StopReason() const { return stop_reason_; }
  const RodSet &Rods() const { return rods_; }
  Vec State() const { return Y_; }
  TS Stepper() const { return ts_; }
  IBCoupling &Coupling() { return coupling_; }
  const SimulationParams &Params() const { return params_; }
  const RepulsionParams &Repulsion() const { return repulsion_params_; }

private:
  // Each component's options, in one block each.
  PetscErrorCode ReadOptions();
  PetscErrorCode SetupRods();
  PetscErrorCode SetupTimeStepper();
  PetscErrorCode SetupFluid();
  PetscErrorCode CheckUnusedOptions();
  PetscErrorCode CheckOptionValues();
  PetscErrorCode CheckRodPlacement();
  PetscErrorCode WarnCoarseRods();
  // Refuses (why null) or describes in *why a step dt that turns a motor by more than 1/8 turn.
  PetscErrorCode CheckMotorStep(PetscReal dt, std::string *why);
  PetscErrorCode StateProblem(Vec Y, std::string &why);
  void UpdateMotors(PetscReal t, Vec Y);
  std::vector<PetscScalar> RodParameters() const;
  // TS callbacks.
  static PetscErrorCode RHSFunction(TS ts, PetscReal t, Vec Y, Vec Ydot, void *ctx);
  static PetscErrorCode PreStep(TS ts);
  static PetscErrorCode PostStep(TS ts);
  static PetscErrorCode Monitor(TS ts, PetscInt step, PetscReal t, Vec Y, void *ctx);
  PetscErrorCode CheckState(PetscInt step, PetscReal t, Vec Y);
  // The output and the checkpoint due at (step, t), if any.
  PetscErrorCode WriteDue(PetscInt step, PetscReal t, Vec Y);
  PetscErrorCode WriteOutput(PetscInt step, PetscReal t, Vec Y);
  // The loads and velocities of the rods at Y for output (nodes_, loads_, velocities_).
  PetscErrorCode OutputLoads(PetscReal t, Vec Y);
  PetscErrorCode WriteCheckpoint(PetscInt step, PetscReal t, PetscReal dt, Vec Y);
  // Removes all checkpoints of output_dir but the -checkpoint_keep latest and `written`.
  void PruneCheckpoints(PetscInt written);
  // The summary of the run on stdout and in status.json.
  PetscErrorCode Summarize(const char *status, PetscInt step, PetscReal t, bool checkpoint);
  PetscErrorCode ReadCheckpoint(const std::string &path);

  MPI_Comm comm_ = MPI_COMM_NULL;
  SimulationParams params_;
  std::array<PetscReal, 3> box_length_{}; // from -domain_length, also without a grid
  std::array<PetscInt, 3> grid_n_{};
  Grid grid_;
  bool have_grid_ = false;
  FluidParams fluid_params_;
  std::unique_ptr<FluidModel> fluid_; // null with -fluid_model none
  RodSet rods_;
  CouplingParams coupling_params_;
  RepulsionParams repulsion_params_;
  RepulsionLoadLaw *repulsion_law_ = nullptr; // owned by coupling_; null with one rod
  SplitParams split_params_;
  LocalDrag drag_; // -drag_: the rods' motion with -fluid_model none
  IBCoupling coupling_;
  std::unique_ptr<ImplicitSplit> split_; // null for explicit TS types
  Markers markers_;
  RunOutput output_;
  TS ts_ = nullptr;
  Vec Y_ = nullptr;
  PetscReal next_output_ = 0, next_checkpoint_ = 0;
  // The state before the current step, kept so that a run stopped by an instability can
  // checkpoint its last good state.
  Vec Y_prev_ = nullptr;
  PetscReal t_prev_ = 0, dt_prev_ = 0;
  PetscInt step_prev_ = 0;
  // -ts_rtol and -ts_atol, and those of steps in contact (SetupTimeStepper).
  PetscReal rtol_ = 0, atol_ = 0, contact_rtol_ = 0, contact_atol_ = 0;
  std::string stop_reason_;
  int signal_ = 0; // SIGTERM or SIGINT that stopped the run
  PetscInt last_output_step_ = -1;
  // Where this process's time stepping started, and the wall clock at Setup.
  PetscInt run_step0_ = 0;
  PetscReal run_t0_ = 0;
  double run_wall0_ = 0;
  PetscBool help_only_ = PETSC_FALSE;
  // Wall clock and step of the first monitored step (0, or the step of a -restart).
  double wall_start_ = 0, wall_last_progress_ = 0;
  PetscInt step_start_ = -1;
  double max_strain_ = 0; // of the last step, over all rods
  std::vector<RodNodes> nodes_;
  std::vector<RodLoads> loads_;
  std::vector<RodVelocities> velocities_;
  // Each rod's motor: the unwrapped angle (rad, kept by checkpoints) and its rate (rad/s; of a
  // load-dependent motor, the mean over the last step).
  std::vector<double> motor_angle_, motor_rate_;
  std::vector<double> motor_angle_prev_; // before the current step, as Y_prev_
  std::vector<double> motor_check_rate_; // |rate| (rad/s) that the aliasing check reads
};

} // namespace flagella
