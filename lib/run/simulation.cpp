// A whole flagella run: set-up, the TS callbacks, checkpoints (the scheme is in simulation.hpp).
#include "run/simulation.hpp"

#include "grid/log_stage.hpp"
#include "io/checkpoint.hpp"
#include "rod/diagnostics.hpp"
#include "run/multirate.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <map>
#include <sstream>

namespace flagella {

namespace {

// The signal that asks the run to stop (set by the handler, read after each step), and whether
// SIGINT is caught (not when the run started with it ignored, as a background job).
volatile std::sig_atomic_t requested_signal = 0, catch_sigint = 0;

std::atomic<int> signals_received{0};

// Asks the run to stop; the default actions return, so that a second signal kills the run (also
// one that another thread receives before they are back).
void RequestStop(int signal) {
  struct sigaction action = {};
  action.sa_handler = SIG_DFL;
  sigaction(SIGTERM, &action, nullptr);
  if (catch_sigint) sigaction(SIGINT, &action, nullptr);
  if (signals_received.fetch_add(1) > 0) std::raise(signal);
  requested_signal = signal;
}

} // namespace

PetscErrorCode Simulation::Setup(MPI_Comm comm) {
  PetscFunctionBeginUser;
  comm_ = comm;
  run_wall0_ = MPI_Wtime();
  PetscCall(CheckOptionValues());
  PetscCall(ReadOptions());
  PetscCall(SetupRods());
  PetscCall(SetupTimeStepper());
  PetscCall(SetupFluid());
  PetscCall(PetscOptionsHasHelp(nullptr, &help_only_));
  if (help_only_) PetscFunctionReturn(0); // -help lists the options; nothing is written
  PetscCall(CheckUnusedOptions());
  if (!params_.restart.empty()) PetscCall(ReadCheckpoint(params_.restart));
  PetscInt step;
  PetscReal t;
  PetscCall(TSGetStepNumber(ts_, &step));
  PetscCall(TSGetTime(ts_, &t));
  PetscCall(output_.Open(comm_, params_.output_dir, rods_, !params_.restart.empty(), step, t));
  PetscFunctionReturn(0);
}

// PETSc keeps the default of a numeric, list or enum option given without a value (-ts_dt as
// the last word of an options file, -grid_n followed by another option), and marks it used.
// So every option without a value is refused unless it is a flag: one of ours read as a bool,
// or one of PETSc's flag forms (monitors, viewers, -help, -snes_mf_operator, ...). The words of
// the database are split as PETSc splits them when it inserts them (PetscOptionsValidKey).
PetscErrorCode Simulation::CheckOptionValues() {
  static const char *const our_flags[] = {"allow_unused_options",
                                          "fluid_advection",
                                          "markers",
                                          "output_fluid",
                                          "allow_initial_contact",
                                          "h",
                                          "ib_contact_near_field_torques"};
  static const char *const petsc_flag_forms[] = {"monitor",
                                                 "view",
                                                 "converged_reason",
                                                 "help",
                                                 "malloc",
                                                 "info",
                                                 "log",
                                                 "options_",
                                                 "snes_mf",
                                                 "_test",
                                                 "on_error",
                                                 "debugger",
                                                 "fp_trap",
                                                 "objects_",
                                                 "version",
                                                 "error_if",
                                                 "nonzero",
                                                 "signal_handler",
                                                 "check_",
                                                 "_draw",
                                                 "saws",
                                                 "final_residual",
                                                 "_use_",
                                                 "_compute_"};
  char *all;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsGetAll(nullptr, &all));
  std::istringstream in(all);
  PetscCall(PetscFree(all));
  std::vector<std::string> words{std::istream_iterator<std::string>(in), {}};
  auto is_key = [](const std::string &w) {
    PetscBool valid;
    return PetscOptionsValidKey(w.c_str(), &valid) == 0 && valid;
  };
  for (size_t i = 0; i < words.size(); ++i) {
    if (!is_key(words[i]) || (i + 1 < words.size() && !is_key(words[i + 1]))) continue;
    const std::string name = words[i].substr(1);
    bool flag = false;
    for (const char *f : our_flags) flag = flag || name == f;
    for (const char *f : petsc_flag_forms) flag = flag || name.find(f) != std::string::npos;
    PetscCheck(flag, comm_, PETSC_ERR_ARG_WRONG,
               "-%s is given without a value (the last word on its line of an options file, or "
               "followed by another option); give it one (a flag that flagella does not know "
               "as one takes true)",
               name.c_str());
  }
  PetscFunctionReturn(0);
}

// The options of the driver and of every component, each read (and validated) in its own block,
// whether the scene uses the component or not, so that -help lists them all.
PetscErrorCode Simulation::ReadOptions() {
  char dir[PETSC_MAX_PATH_LEN], restart[PETSC_MAX_PATH_LEN] = "";
  MPI_Comm comm = comm_;
  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(dir, params_.output_dir.c_str(), sizeof(dir)));
  PetscOptionsBegin(comm, nullptr, "flagella: flexible bacterial flagella in a viscous fluid",
                    "Simulation");
  PetscCall(PetscOptionsInt("-rods", "Number of flagella K (options rod0_ .. rod<K-1>_)",
                            "Simulation", params_.rods, &params_.rods, nullptr));
  PetscCall(PetscOptionsString("-output_dir", "Directory for the output files", "Simulation", dir,
                               dir, sizeof(dir), nullptr));
  PetscCall(PetscOptionsReal("-output_interval", "Simulated time between outputs (s)", "Simulation",
                             params_.output_interval, &params_.output_interval, nullptr));
  PetscCall(PetscOptionsReal("-max_strain",
                             "Stop the run when a shear or stretch strain exceeds this",
                             "Simulation", params_.max_strain, &params_.max_strain, nullptr));
  PetscCall(PetscOptionsReal(
      "-checkpoint_interval", "Simulated time between HDF5 checkpoints (s); 0 for none",
      "Simulation", params_.checkpoint_interval, &params_.checkpoint_interval, nullptr));
  PetscCall(PetscOptionsInt(
      "-checkpoint_keep",
      "Keep only the latest N checkpoints in -output_dir (and the one the run restarted from); "
      "0 keeps all",
      "Simulation", params_.checkpoint_keep, &params_.checkpoint_keep, nullptr));
  PetscCall(PetscOptionsString("-restart",
                               "Continue the run from this checkpoint file; the restart may "
                               "change -ts_dt, the TS type and its tolerances, the output "
                               "options, -ts_max_time (later than the checkpoint) and "
                               "-checkpoint_interval, but not the grid, -domain_length, the "
                               "rods, their material or -fluid_model",
                               "Simulation", restart, restart, sizeof(restart), nullptr));
  PetscCall(PetscOptionsBool("-output_fluid",
                             "Write velocity, vorticity and pressure at the cell centres at output "
                             "times (fluid.pvd)",
                             "Simulation", params_.output_fluid, &params_.output_fluid, nullptr));
  PetscCall(PetscOptionsBool("-allow_unused_options",
                             "Run even if some given options are never used", "Simulation",
                             params_.allow_unused, &params_.allow_unused, nullptr));
  PetscCall(PetscOptionsBool("-allow_initial_contact",
                             "Let rods start closer than -ib_repulsion_distance (in contact: the "
                             "repulsion pushes them apart), not at the same motor position",
                             "Simulation", params_.allow_initial_contact,
                             &params_.allow_initial_contact, nullptr));
  PetscCall(PetscOptionsReal("-ib_contact_rtol",
                             "-ts_rtol of a step that starts with rods in contact (closer than "
                             "-ib_repulsion_distance, or carrying a contact force); 0: -ts_rtol",
                             "Simulation", params_.contact_rtol, &params_.contact_rtol, nullptr));
  PetscCall(PetscOptionsReal("-ib_contact_atol",
                             "-ts_atol of a step that starts with rods in contact; 0: -ts_atol",
                             "Simulation", params_.contact_atol, &params_.contact_atol, nullptr));
  PetscOptionsEnd();
  params_.output_dir = dir;
  params_.restart = restart;
  next_checkpoint_ = params_.checkpoint_interval;
  PetscCheck(params_.checkpoint_interval >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-checkpoint_interval must be non-negative (s), got %g",
             (double)params_.checkpoint_interval);
  PetscCheck(params_.checkpoint_keep >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-checkpoint_keep must be non-negative (0 keeps all), got %" PetscInt_FMT,
             params_.checkpoint_keep);
  PetscCheck(params_.contact_rtol >= 0 && std::isfinite(params_.contact_rtol), comm,
             PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_contact_rtol must be finite and non-negative (0: -ts_rtol), got %g",
             (double)params_.contact_rtol);
  PetscCheck(params_.contact_atol >= 0 && std::isfinite(params_.contact_atol), comm,
             PETSC_ERR_ARG_OUTOFRANGE,
             "-ib_contact_atol must be finite and non-negative (0: -ts_atol), got %g",
             (double)params_.contact_atol);
  PetscCheck(params_.rods >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-rods must be at least 1, got %" PetscInt_FMT, params_.rods);
  PetscCheck(params_.output_interval > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-output_interval must be positive (s), got %g", (double)params_.output_interval);
  // A strain of 1 stretches a segment to twice its length or shears it by 45 degrees: beyond it
  // the rod is no rod, and the check would let a blow-up run into non-finite loads.
  PetscCheck(params_.max_strain > 0 && params_.max_strain <= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-max_strain must be in (0, 1] (a strain above 1 is no rod any more), got %g",
             (double)params_.max_strain);

  PetscCall(GridSizeFromOptions(comm, nullptr, grid_n_, box_length_));
  PetscCall(FluidParamsFromOptions(comm, nullptr, fluid_params_));
  PetscCall(CouplingParamsFromOptions(comm, coupling_params_));
  PetscCall(RepulsionParamsFromOptions(comm, repulsion_params_));
  PetscCall(SplitParamsFromOptions(comm, split_params_));
  PetscCall(LocalDragFromOptions(comm, drag_));
  PetscCall(markers_.Setup(comm, {box_length_[0], box_length_[1], box_length_[2]}));
  // Read here, before any PETSc object reads its options, so that -help lists ours together.
  PetscCall(RodSetFromOptions(comm, params_.rods, box_length_[0] / grid_n_[0], rods_));
  const bool fluid = fluid_params_.model != FLUID_MODEL_NONE;
  PetscCheck(!params_.output_fluid || fluid, comm, PETSC_ERR_ARG_INCOMP,
             "-output_fluid needs a fluid; -fluid_model none has none");
  PetscCheck(!markers_.Enabled() || fluid, comm, PETSC_ERR_ARG_INCOMP,
             "-markers needs a fluid to move in; -fluid_model none has none");
  PetscFunctionReturn(0);
}

// Grid (unless there is no fluid), rods and their initial state.
PetscErrorCode Simulation::SetupRods() {
  MPI_Comm comm = comm_;
  const std::array<PetscReal, 3> &length = box_length_;
  PetscFunctionBeginUser;
  // The grid's spacing sets the default rod spacing h/2 in every model.
  if (fluid_params_.model != FLUID_MODEL_NONE) {
    PetscCall(GridCreate(comm, grid_n_, length, grid_));
    have_grid_ = true;
  }
  PetscCall(WarnCoarseRods());
  if (have_grid_)
    for (size_t r = 0; r < rods_.rods.size(); ++r) {
      // Rod positions are not wrapped: a rod must start inside the periodic box.
      const RodParams &rod = rods_.rods[r];
      const Eigen::Vector3d &axis = rod.motor->Axis();
      const Eigen::Vector3d a = rod.motor_position, b = a + rod.length * axis;
      bool inside = true;
      for (int d = 0; d < 3; ++d)
        inside = inside && std::min(a[d], b[d]) >= 0 && std::max(a[d], b[d]) <= length[d];
      PetscCheck(
          inside, comm, PETSC_ERR_ARG_OUTOFRANGE,
          "rod %zu does not fit in the box: it starts straight from (%g, %g, %g) to (%g, %g, "
          "%g) um, outside [0, %g] x [0, %g] x [0, %g] um; check -rod%zu_motor_position, "
          "-rod%zu_motor_axis, -rod%zu_length and -domain_length",
          r, a[0], a[1], a[2], b[0], b[1], b[2], (double)length[0], (double)length[1],
          (double)length[2], r, r, r);
    }
  PetscCall(RodStateCreate(PETSC_COMM_SELF, rods_, &Y_));
  PetscCall(RodStateSetInitial(rods_, 0, Y_));
  motor_angle_.assign(rods_.rods.size(), 0.0);
  motor_rate_.assign(rods_.rods.size(), 0.0);
  motor_check_rate_.assign(rods_.rods.size(), 0.0);
  for (size_t r = 0; r < rods_.rods.size(); ++r)
    if (rods_.rods[r].motor->Prescribed()) motor_rate_[r] = rods_.rods[r].motor->Rate();
  PetscCall(CheckRodPlacement());
  PetscCall(VecDuplicate(Y_, &Y_prev_));
  PetscFunctionReturn(0);
}

// Every rod has its own motor position (or the scene gives one for all rods, -rod_motor_position),
// and no two rods start closer than the repulsion distance.
PetscErrorCode Simulation::CheckRodPlacement() {
  PetscBool common;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-rod_motor_position", &common));
  for (size_t r = 0; r < rods_.rods.size(); ++r) {
    PetscBool own;
    const std::string name = "-rod" + std::to_string(r) + "_motor_position";
    PetscCall(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &own));
    PetscCheck(own || common, comm_, PETSC_ERR_ARG_WRONG,
               "rod %zu of -rods %" PetscInt_FMT " has no %s (and the scene gives no "
               "-rod_motor_position for all rods); give each rod its position",
               r, params_.rods, name.c_str());
  }
  PetscCall(RodStateGetNodes(rods_, Y_, nodes_));
  const double D = repulsion_params_.distance;
  for (size_t a = 0; a < nodes_.size(); ++a)
    for (size_t b = a + 1; b < nodes_.size(); ++b) {
      const RodParams &p = rods_.rods[a], &q = rods_.rods[b];
      PetscCheck(p.motor_position != q.motor_position, comm_, PETSC_ERR_ARG_WRONG,
                 "rods %zu and %zu start at the same motor position (%g, %g, %g) um; give each "
                 "rod its own -rod<i>_motor_position",
                 a, b, p.motor_position[0], p.motor_position[1], p.motor_position[2]);
      for (size_t k = 0; k < nodes_[a].size() && !params_.allow_initial_contact; ++k)
        for (size_t l = 0; l < nodes_[b].size(); ++l) {
          const double d = (nodes_[a].X[k] - nodes_[b].X[l]).norm();
          PetscCheck(d >= D, comm_, PETSC_ERR_ARG_WRONG,
                     "rods %zu and %zu overlap at the start: node %zu of rod %zu and node %zu of "
                     "rod %zu are %g um apart, closer than -ib_repulsion_distance %g um; move "
                     "-rod%zu_motor_position or -rod%zu_motor_position (or give "
                     "-allow_initial_contact)",
                     a, b, k, a, l, b, d, D, a, b);
        }
    }
  PetscFunctionReturn(0);
}

// Resolution that postprocess/SPEED_ACCURACY.md section 2 finds meaningful: its coarsest rod,
// ds = 0.156 um on the 6 um rod, has 39 nodes (within 0.9 % of ds = 0.078 um); below 39 nodes
// nothing was measured. And the helix radius at or above h: 64^3 (h = 0.156 um < 0.19 um) is
// within 2.3 % in the radius of 128^3, while 32^3 (h = 0.31 um) is 7 % off in the radius and
// 48 % in the wave speed.
PetscErrorCode Simulation::WarnCoarseRods() {
  constexpr PetscInt kMinNodes = 39;
  PetscFunctionBeginUser;
  const double h = box_length_[0] / grid_n_[0];
  for (size_t r = 0; r < rods_.rods.size(); ++r) {
    const RodParams &p = rods_.rods[r];
    const RodMaterial &m = p.material;
    const double kappa = std::hypot(m.kappa1, m.kappa2);
    const double radius = kappa > 0 ? kappa / (kappa * kappa + m.tau * m.tau) : 0;
    const bool few = p.M < kMinNodes, thin = have_grid_ && radius > 0 && radius < h;
    if (!few && !thin) continue;
    std::ostringstream msg;
    msg.precision(3);
    msg << "flagella: warning: rod " << r << " is coarse:";
    if (few)
      msg << " " << p.M << " nodes (ds = " << p.ds << " um), fewer than " << kMinNodes << ";";
    if (thin)
      msg << " its rest-helix radius " << radius << " um is below the grid spacing h = " << h
          << " um;";
    msg << " postprocess/SPEED_ACCURACY.md section 2 measured shapes with at least " << kMinNodes
        << " nodes and the radius at least h (at 32^3, radius < h, the radius is 7 % and the wave "
           "speed 48 % off 128^3)\n";
    PetscCall(PetscPrintf(comm_, "%s", msg.str().c_str()));
    break;
  }
  PetscFunctionReturn(0);
}

// A motor that turns more than 1/8 of a turn in a step is aliased: the step no longer samples
// its rotation (the imposed orientation jumps, the rod cannot follow). A load-dependent motor
// is checked at its last rate, and before the first step at its zero-load rate (a curve) or not
// at all (a constant torque).
constexpr double kMaxMotorTurnsPerStep = 0.125;

PetscErrorCode Simulation::CheckMotorStep(PetscReal dt, std::string *why) {
  PetscFunctionBeginUser;
  for (size_t r = 0; r < rods_.rods.size(); ++r) {
    const Motor &motor = *rods_.rods[r].motor;
    const double rate =
        (motor.Prescribed() || !why ? std::abs(motor.Rate()) : motor_check_rate_[r]) /
        (2 * M_PI); // Hz
    const double turns = rate * dt;
    if (turns <= kMaxMotorTurnsPerStep) continue;
    std::ostringstream msg;
    msg.precision(6);
    msg << "rod " << r << "'s motor at " << rate << " Hz ("
        << (motor.Prescribed() ? "-rod" + std::to_string(r) + "_motor_frequency"
                               : std::string(why ? "its rate now" : "its zero-load rate"))
        << ") turns " << turns << " turns in a step of " << dt
        << " s, more than the limit of 1/8 turn per step (dt <= " << kMaxMotorTurnsPerStep / rate
        << " s at this rate)";
    PetscCheck(why, comm_, PETSC_ERR_ARG_OUTOFRANGE, "%s; reduce -ts_dt or the motor frequency",
               msg.str().c_str());
    *why = msg.str();
    break;
  }
  PetscFunctionReturn(0);
}

// Unwraps each motor's angle after a step (a step turns a motor by at most 1/8 turn); a
// load-dependent motor's rate is its mean over the step.
void Simulation::UpdateMotors(PetscReal t, Vec Y) {
  const PetscScalar *y;
  VecGetArrayRead(Y, &y);
  for (size_t r = 0; r < rods_.rods.size(); ++r) {
    const Motor &motor = *rods_.rods[r].motor;
    if (motor.Prescribed()) {
      motor_angle_[r] = motor.Rate() * t;
      continue;
    }
    const PetscScalar *q = y + kRodNodeDof * rods_.offset[r] + 3;
    const double theta = motor.AngleOf(Eigen::Quaterniond(q[0], q[1], q[2], q[3]));
    const double turn = std::remainder(theta - motor_angle_[r], 2 * M_PI);
    motor_angle_[r] += turn;
    if (t > t_prev_) motor_rate_[r] = turn / (t - t_prev_);
    // The aliasing check reads the rate of the step's last right-hand side too: a step that
    // turns more than half a turn looks slow from its angles.
    motor_check_rate_[r] = std::abs(motor_rate_[r]);
    const std::vector<RodVelocities> &last = coupling_.Velocities();
    if (fluid_ && r < last.size() && !last[r].Omega.empty())
      motor_check_rate_[r] =
          std::max(motor_check_rate_[r], std::abs(last[r].Omega[0].dot(motor.Axis())));
  }
  VecRestoreArrayRead(Y, &y);
}

// The TS on the Lagrangian state, with the defaults of the paper's scheme.
PetscErrorCode Simulation::SetupTimeStepper() {
  MPI_Comm comm = comm_;
  PetscFunctionBeginUser;
  PetscCall(TSCreate(PETSC_COMM_SELF, &ts_));
  PetscCall(TSSetApplicationContext(ts_, this));
  PetscCall(TSSetProblemType(ts_, TS_NONLINEAR));
  PetscCall(TSSetType(ts_, TSEULER));
  PetscCall(TSSetTime(ts_, 0));
  PetscCall(TSSetTimeStep(ts_, 1e-7));
  PetscCall(TSSetMaxTime(ts_, 1e-3));
  PetscCall(TSSetMaxSteps(ts_, PETSC_MAX_INT));
  PetscCall(TSSetExactFinalTime(ts_, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetErrorIfStepFails(ts_, PETSC_FALSE)); // Run() reports a failed step
  PetscCall(TSSetRHSFunction(ts_, nullptr, RHSFunction, this));
  PetscCall(TSSetPreStep(ts_, PreStep));
  PetscCall(TSSetPostStep(ts_, PostStep));
  PetscCall(TSMonitorSet(ts_, Monitor, this, nullptr));
  // The linear systems of the implicit types are small and sparse (7 unknowns a node): by
  // default solved by LU of the IJacobian, applied once, which is exact (-pc_type and -ksp_type
  // choose others; with -snes_mf_operator the operator is the whole G, and GMRES takes the LU as
  // its preconditioner; with -snes_mf, GMRES alone). Ordered by approximate minimum degree: with
  // rods in contact the factorization is 9x faster than with nested dissection (2-3x with the
  // matrix of scalars before the 7 x 7 blocks; SPEED_ACCURACY.md section 5).
  SNES snes;
  KSP ksp;
  PC pc;
  PetscBool mf = PETSC_FALSE, mf_operator = PETSC_FALSE;
  PetscCall(TSGetSNES(ts_, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-snes_mf", &mf, nullptr));
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-snes_mf_operator", &mf_operator, nullptr));
  PetscCall(KSPSetType(ksp, mf || mf_operator ? KSPGMRES : KSPPREONLY));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCLU));
  PetscCall(PCFactorSetMatOrderingType(pc, MATORDERINGAMD));
  PetscCall(MultirateRegister());
  PetscCall(TSSetFromOptions(ts_));
  PetscCall(MultirateCheck(ts_));
  PetscCall(TSGetTolerances(ts_, &atol_, nullptr, &rtol_, nullptr));
  contact_rtol_ = params_.contact_rtol > 0 ? params_.contact_rtol : rtol_;
  contact_atol_ = params_.contact_atol > 0 ? params_.contact_atol : atol_;
  PetscReal dt;
  PetscCall(TSGetTimeStep(ts_, &dt));
  PetscCheck(dt > 0 && std::isfinite(dt), comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_dt must be positive (s), got %g", (double)dt);
  // Fixed steps are checked here; adaptive ones after each step (CheckState).
  TSAdapt adapt;
  PetscBool fixed;
  PetscCall(TSGetAdapt(ts_, &adapt));
  PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &fixed));
  if (fixed) PetscCall(CheckMotorStep(dt, nullptr));
  PetscFunctionReturn(0);
}

// The fluid model, its coupling to the rods with the load laws, and the split of implicit TS
// types.
PetscErrorCode Simulation::SetupFluid() {
  PetscFunctionBeginUser;
  if (have_grid_) {
    PetscReal dt;
    PetscCall(TSGetTimeStep(ts_, &dt));
    PetscCall(FluidModelCreate(grid_, fluid_params_, dt, fluid_));
    PetscCall(fluid_->CheckTimeStepper(ts_));
    PetscCall(coupling_.Setup(grid_, rods_, coupling_params_, fluid_.get()));
    coupling_.RegisterLoadLaw(std::make_unique<ElasticLoadLaw>());
    if (rods_.rods.size() >= 2) {
      auto repulsion = std::make_unique<RepulsionLoadLaw>(repulsion_params_);
      repulsion_law_ = repulsion.get();
      coupling_.RegisterLoadLaw(std::move(repulsion));
    }
  }
  // Every type but the explicit ones integrates the local part of G implicitly (see
  // simulation.hpp); with no fluid that part is all of G.
  TSType type;
  PetscBool explicit_type = PETSC_FALSE;
  PetscCall(TSGetType(ts_, &type));
  for (const char *name : {TSEULER, TSRK, TSSSP})
    if (!explicit_type) PetscCall(PetscStrcmp(type, name, &explicit_type));
  if (!explicit_type && (!fluid_ || fluid_->Instantaneous())) {
    split_ = std::make_unique<ImplicitSplit>();
    PetscCall(
        split_->Setup(comm_, ts_, rods_, fluid_ ? &coupling_ : nullptr, split_params_, drag_, Y_));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::CheckUnusedOptions() {
  PetscInt count;
  char **names, **values;
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsLeftGet(nullptr, &count, &names, &values));
  std::string list;
  PetscInt unused = 0;
  for (PetscInt i = 0; i < count; ++i) {
    // Viewers and tests that PETSc reads only when a solve ends (-ts_view, -ksp_view_mat,
    // -snes_test_jacobian, ...) are not unused yet.
    const std::string name = names[i];
    if (name.find("view") != std::string::npos || name.find("_test_") != std::string::npos)
      continue;
    list += " -" + name;
    if (values[i]) list += std::string(" ") + values[i];
    ++unused;
  }
  PetscCall(PetscOptionsLeftRestore(nullptr, &count, &names, &values));
  if (unused > 0 && params_.allow_unused)
    PetscCall(
        PetscPrintf(comm_, "flagella: warning: options given but not used:%s\n", list.c_str()));
  PetscCheck(unused == 0 || params_.allow_unused, comm_, PETSC_ERR_ARG_WRONG,
             "options given but never used (mistyped, or not for this scene):%s. "
             "Add -allow_unused_options to run anyway",
             list.c_str());
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::RHSFunction(TS ts, PetscReal t, Vec Y, Vec Ydot, void *ctx) {
  auto *sim = static_cast<Simulation *>(ctx);
  PetscFunctionBeginUser;
  // A stage that has blown up stops the run (PostStep) instead of failing in the fluid solve.
  std::string why;
  PetscCall(sim->StateProblem(Y, why));
  if (!why.empty()) {
    if (!sim->Stopped()) {
      std::ostringstream msg;
      msg.precision(6);
      msg << "unstable in the step from t = " << sim->t_prev_ << " s (step " << sim->step_prev_
          << "): at a stage at t = " << t << " s " << why
          << "; reduce -ts_dt or use a more stable -ts_type";
      sim->stop_reason_ = msg.str();
    }
    PetscCall(VecSet(Ydot, 0));
    PetscFunctionReturn(0);
  }
  if (sim->split_) {
    PetscCall(sim->split_->ExplicitRate(ts, t, Y, Ydot));
  } else if (sim->fluid_) {
    PetscReal dt;
    PetscCall(TSGetTimeStep(ts, &dt));
    PetscCall(sim->coupling_.RHS(t, dt, Y, Ydot));
  } else {
    PetscCall(LocalDragRHS(sim->rods_, sim->drag_, t, Y, Ydot));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::PreStep(TS ts) {
  Simulation *sim;
  Vec Y;
  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &sim));
  PetscCall(TSGetSolution(ts, &Y));
  PetscCall(VecCopy(Y, sim->Y_prev_));
  sim->motor_angle_prev_ = sim->motor_angle_;
  PetscCall(TSGetTime(ts, &sim->t_prev_));
  PetscCall(TSGetTimeStep(ts, &sim->dt_prev_));
  PetscCall(TSGetStepNumber(ts, &sim->step_prev_));
  // The step's tolerances from the state it starts from, so that a restart chooses the same.
  if (sim->repulsion_law_ &&
      (sim->contact_rtol_ != sim->rtol_ || sim->contact_atol_ != sim->atol_)) {
    PetscCall(RodStateGetNodes(sim->rods_, Y, sim->nodes_));
    const bool contact = sim->repulsion_law_->InContact(sim->rods_, sim->nodes_);
    PetscCall(TSSetTolerances(ts, contact ? sim->contact_atol_ : sim->atol_, nullptr,
                              contact ? sim->contact_rtol_ : sim->rtol_, nullptr));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::PostStep(TS ts) {
  Simulation *sim;
  PetscReal t;
  PetscInt step;
  Vec Y;
  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &sim));
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSGetStepNumber(ts, &step));
  PetscCall(TSGetSolution(ts, &Y));
  PetscCall(RodStateNormalizeAndImposeMotors(sim->rods_, t, Y));
  sim->UpdateMotors(t, Y);
  PetscCall(sim->CheckState(step, t, Y));
  // The laws' own state (the contacts' carried forces) follows a good step only: a run that
  // stops writes the state before the step, with what went with it.
  if (sim->fluid_ && !sim->Stopped()) {
    PetscCall(RodStateGetNodes(sim->rods_, Y, sim->nodes_));
    sim->coupling_.AcceptStep(sim->nodes_);
    if (sim->split_) sim->split_->ForgetRate();
  }
  // Forward Euler with the fluid velocity of the step's last right-hand side.
  if (sim->markers_.Enabled() && !sim->Stopped())
    PetscCall(sim->markers_.Move(sim->grid_, (int)sim->coupling_params_.kernel_width,
                                 sim->coupling_.FluidVelocity(), t, t - sim->t_prev_));
  // A signal stops every rank after the same step.
  int signal = requested_signal;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &signal, 1, MPI_INT, MPI_MAX, sim->comm_));
  if (signal && !sim->Stopped()) {
    sim->signal_ = signal;
    sim->stop_reason_ = std::string("interrupted by ") + (signal == SIGINT ? "SIGINT" : "SIGTERM");
  }
  if (sim->Stopped()) PetscCall(TSSetConvergedReason(ts, TS_CONVERGED_USER));
  PetscFunctionReturn(0);
}

// Describes in why a state with a non-finite value or a node farther from its motor than twice
// the rod's length (only a rod stretched to twice its length reaches there); empty if none.
PetscErrorCode Simulation::StateProblem(Vec Y, std::string &why) {
  const PetscScalar *y;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(Y, &y));
  for (size_t r = 0; r < rods_.rods.size() && why.empty(); ++r) {
    const RodParams &rod = rods_.rods[r];
    for (PetscInt k = 0; k < rod.M && why.empty(); ++k) {
      const PetscScalar *node = y + kRodNodeDof * (rods_.offset[r] + k);
      const Eigen::Map<const Eigen::Matrix<PetscScalar, kRodNodeDof, 1>> v(node);
      const double d = (Eigen::Vector3d(node[0], node[1], node[2]) - rod.motor_position).norm();
      if (!v.allFinite())
        why = "rod " + std::to_string(r) + " node " + std::to_string(k) +
              " has a non-finite position or orientation";
      else if (!(d <= 2 * rod.length))
        why = "rod " + std::to_string(r) + " node " + std::to_string(k) + " is " +
              std::to_string(d) + " um from its motor, more than twice the rod's length";
    }
  }
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::CheckState(PetscInt step, PetscReal t, Vec Y) {
  PetscFunctionBeginUser;
  if (Stopped()) PetscFunctionReturn(0); // a stage of the step blew up (RHSFunction)
  PetscCall(RodStateGetNodes(rods_, Y, nodes_));
  std::ostringstream why;
  std::string problem, aliased;
  // Adaptive steps grow: the step just taken must not alias a motor (the likely cause of the rest).
  PetscCall(CheckMotorStep(t - t_prev_, &aliased));
  why << aliased;
  if (why.str().empty()) PetscCall(StateProblem(Y, problem));
  why << problem;
  if (why.str().empty() && fluid_) {
    // The loads and the fluid velocity of the step's last right-hand side: non-finite, or a
    // fluid that crosses the box in one step.
    for (size_t r = 0; r < coupling_.Loads().size() && why.str().empty(); ++r)
      for (size_t k = 0; k < coupling_.Loads()[r].f.size(); ++k)
        if (!coupling_.Loads()[r].f[k].allFinite() || !coupling_.Loads()[r].n[k].allFinite()) {
          why << "rod " << r << " node " << k << " has a non-finite load";
          break;
        }
    PetscReal u_max = 0;
    if (why.str().empty() && coupling_.FluidVelocity())
      PetscCall(VecNorm(coupling_.FluidVelocity(), NORM_INFINITY, &u_max));
    const double dt = t - t_prev_, L = *std::max_element(box_length_.begin(), box_length_.end());
    if (why.str().empty() && !(u_max * dt <= L))
      why << "the fluid velocity " << u_max << " um/s crosses the box (" << L
          << " um) in the step of " << dt << " s";
  }
  for (size_t r = 0; r < nodes_.size() && why.str().empty(); ++r) {
    const RodMaxStrain s = MaxStrains(rods_.rods[r].material, rods_.rods[r].ds, nodes_[r]);
    const double worst = std::max({s.shear1, s.shear2, s.stretch});
    if (r == 0) max_strain_ = 0;
    max_strain_ = std::max(max_strain_, worst);
    if (!(worst <= params_.max_strain))
      why << "rod " << r << " max strain " << worst << " (shear " << s.shear1 << ", " << s.shear2
          << ", stretch " << s.stretch << ") exceeds -max_strain " << params_.max_strain;
  }
  if (!why.str().empty()) {
    std::ostringstream msg;
    msg.precision(6);
    msg << "unstable at step " << step << ", t = " << t << " s: " << why.str()
        << "; reduce -ts_dt or use a more stable -ts_type";
    stop_reason_ = msg.str();
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::Monitor(TS ts, PetscInt step, PetscReal t, Vec Y, void *ctx) {
  auto *sim = static_cast<Simulation *>(ctx);
  PetscFunctionBeginUser;
  if (sim->Stopped()) PetscFunctionReturn(0);
  const double wall = MPI_Wtime();
  if (sim->step_start_ < 0) {
    sim->step_start_ = step;
    sim->wall_start_ = sim->wall_last_progress_ = wall;
  }
  PetscCall(sim->WriteDue(step, t, Y));
  if (step > sim->step_start_ && wall - sim->wall_last_progress_ >= 5) {
    PetscReal dt, t_max;
    PetscCall(TSGetTimeStep(ts, &dt));
    PetscCall(TSGetMaxTime(ts, &t_max));
    const double per_step = (wall - sim->wall_start_) / (step - sim->step_start_);
    const double eta = per_step * (t_max - t) / dt;
    PetscCall(PetscPrintf(sim->comm_,
                          "step %" PetscInt_FMT "  t %.6e s  dt %.3e s  %5.1f%%  %.3e s/step  "
                          "ETA %.0f s  max strain %.2e\n",
                          step, (double)t, (double)dt, 100 * t / t_max, per_step, eta,
                          sim->max_strain_));
    sim->wall_last_progress_ = wall;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::WriteDue(PetscInt step, PetscReal t, Vec Y) {
  PetscFunctionBeginUser;
  if (t >= next_output_ - 1e-9 * params_.output_interval) {
    PetscCall(WriteOutput(step, t, Y));
    while (next_output_ <= t + 1e-9 * params_.output_interval)
      next_output_ += params_.output_interval;
  }
  const PetscReal every = params_.checkpoint_interval;
  if (every > 0 && step > 0 && t >= next_checkpoint_ - 1e-9 * every) {
    while (next_checkpoint_ <= t + 1e-9 * every) next_checkpoint_ += every;
    PetscReal dt;
    PetscCall(TSGetTimeStep(ts_, &dt));
    PetscCall(WriteCheckpoint(step, t, dt, Y));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::OutputLoads(PetscReal t, Vec Y) {
  PetscFunctionBeginUser;
  PetscCall(RodStateGetNodes(rods_, Y, nodes_));
  velocities_.resize(nodes_.size());
  if (!fluid_) {
    loads_.resize(nodes_.size());
    for (size_t r = 0; r < nodes_.size(); ++r) {
      const RodParams &rod = rods_.rods[r];
      loads_[r].Resize(nodes_[r].size());
      loads_[r].SetZero();
      AddElasticLoads(rod.material, rod.ds, nodes_[r], loads_[r]);
      velocities_[r].V.resize(nodes_[r].size());
      for (size_t k = 0; k < nodes_[r].size(); ++k)
        velocities_[r].V[k] = k == 0 ? Eigen::Vector3d::Zero().eval()
                                     : (loads_[r].f[k] / (drag_.zeta_t * rod.ds)).eval();
    }
    PetscFunctionReturn(0);
  }
  coupling_.ComputeLoads(t, nodes_, loads_);
  // The velocities of the last right-hand side (zero before the first step).
  const auto &last = coupling_.Velocities();
  for (size_t r = 0; r < nodes_.size(); ++r)
    velocities_[r].V =
        r < last.size() && last[r].V.size() == nodes_[r].size()
            ? last[r].V
            : std::vector<Eigen::Vector3d>(nodes_[r].size(), Eigen::Vector3d::Zero());
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::WriteOutput(PetscInt step, PetscReal t, Vec Y) {
  static LogStage stage;
  PetscFunctionBeginUser;
  PetscCall(InLogStage("Output", stage, [&] {
    PetscFunctionBeginUser;
    PetscCall(OutputLoads(t, Y));
    PetscCall(output_.WriteRods(step, t, nodes_, loads_, velocities_, motor_angle_, motor_rate_));
    last_output_step_ = step;
    if (markers_.Enabled())
      PetscCall(output_.WriteMarkers(step, t, markers_.Positions(), markers_.SeedTimes()));
    if (params_.output_fluid) {
      // The fluid of the last right-hand side (at rest before the first step).
      Vec p;
      PetscCall(fluid_->Pressure(&p));
      PetscCall(output_.WriteFluid(step, t, grid_, coupling_.FluidVelocity(), p));
    }
    PetscFunctionReturn(0);
  }));
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::WriteCheckpoint(PetscInt step, PetscReal t, PetscReal dt, Vec Y) {
  Checkpoint c;
  PetscInt n;
  const PetscScalar *y;
  PetscFunctionBeginUser;
  c.time = t, c.step = step, c.dt = dt;
  c.next_output = next_output_, c.next_checkpoint = next_checkpoint_;
  c.rod_count = (PetscInt)rods_.rods.size(), c.nodes = rods_.NumNodes();
  for (int d = 0; d < 3; ++d) c.grid_n[d] = have_grid_ ? grid_.n[d] : 0;
  c.domain_length = box_length_;
  c.fluid_model = (PetscInt)fluid_params_.model;
  c.rod_parameters = RodParameters();
  for (const RodParams &p : rods_.rods)
    c.hook_parameters.insert(c.hook_parameters.end(), {(PetscScalar)p.material.hook_segments,
                                                       p.material.hook_a1, p.material.hook_a2});
  PetscCall(VecGetSize(Y, &n));
  PetscCall(VecGetArrayRead(Y, &y));
  c.state.assign(y, y + n);
  PetscCall(VecRestoreArrayRead(Y, &y));
  const std::vector<double> &phase = output_.TipPhase();
  c.tip_phase.assign(phase.begin(), phase.end());
  c.tip_phase.resize(rods_.rods.size() * (rods_.rods.size() - 1) / 2, 0.0);
  c.motor_angle = motor_angle_;
  if (repulsion_law_)
    for (const auto &[pair, lambda] : repulsion_law_->Carried()) {
      c.contact_forces.insert(c.contact_forces.end(),
                              {(PetscScalar)pair.first, (PetscScalar)pair.second, lambda});
      ++c.contact_pairs;
    }
  c.fluid_velocity = fluid_ ? fluid_->StateVelocity() : nullptr;
  const std::vector<Eigen::Vector3d> &X = markers_.Positions();
  c.markers = (PetscInt)X.size();
  c.marker_seedings = (PetscInt)markers_.Seedings();
  for (const Eigen::Vector3d &x : X)
    c.marker_positions.insert(c.marker_positions.end(), x.data(), x.data() + 3);
  c.marker_seed_time = markers_.SeedTimes();
  const std::string path = params_.output_dir + "/checkpoint_" + std::to_string(step) + ".h5";
  PetscCall(CheckpointWrite(comm_, path, c));
  PruneCheckpoints(step);
  PetscFunctionReturn(0);
}

// The physical parameters of the rods that a restart must keep, in the order of the checkpoint's
// /rod_parameters.
std::vector<PetscScalar> Simulation::RodParameters() const {
  std::vector<PetscScalar> v;
  for (const RodParams &p : rods_.rods) {
    const RodMaterial &m = p.material;
    v.insert(v.end(), {p.length, m.a1, m.a2, m.a3, m.b1, m.b2, m.b3, m.kappa1, m.kappa2, m.tau});
  }
  return v;
}

void Simulation::PruneCheckpoints(PetscInt written) {
  PetscMPIInt rank;
  MPI_Comm_rank(comm_, &rank);
  if (params_.checkpoint_keep == 0 || rank != 0) return;
  std::map<long long, std::filesystem::path> found; // by step
  std::error_code ec;
  for (const auto &entry : std::filesystem::directory_iterator(params_.output_dir, ec)) {
    const std::string name = entry.path().filename().string();
    const size_t digits = name.size() - std::strlen("checkpoint_.h5");
    if (name.size() > 14 && name.rfind("checkpoint_", 0) == 0 &&
        name.compare(name.size() - 3, 3, ".h5") == 0 &&
        name.find_first_not_of("0123456789", 11) == 11 + digits &&
        (params_.restart.empty() ||
         !std::filesystem::equivalent(entry.path(), params_.restart, ec)))
      found.emplace(std::stoll(name.substr(11, digits)), entry.path());
  }
  found.erase(written);
  PetscInt others = params_.checkpoint_keep - 1; // besides the one just written
  for (auto it = found.rbegin(); it != found.rend(); ++it)
    if (others-- <= 0) std::filesystem::remove(it->second, ec);
}

// The header's checks against the options, then the data.
PetscErrorCode Simulation::ReadCheckpoint(const std::string &path) {
  static const char *const rod_names[Checkpoint::kRodParameters] = {
      "length", "a1", "a2", "a3", "b1", "b2", "b3", "kappa1", "kappa2", "tau"};
  static const char *const model_names[] = {"stokes", "navier_stokes", "none"};
  Checkpoint c;
  PetscFunctionBeginUser;
  PetscCall(CheckpointReadHeader(comm_, path, c));
  PetscReal t_max;
  PetscCall(TSGetMaxTime(ts_, &t_max));
  PetscCheck(t_max > c.time, comm_, PETSC_ERR_ARG_OUTOFRANGE,
             "-restart %s: the checkpoint is at t = %g s, and -ts_max_time %g s is not later: "
             "nothing to continue; give a later -ts_max_time",
             path.c_str(), (double)c.time, (double)t_max);
  // Checkpoints from before these were stored leave them unknown (0, -1, none): not checked.
  for (int d = 0; d < 3; ++d)
    PetscCheck(c.domain_length[d] == 0 || c.domain_length[d] == box_length_[d], comm_,
               PETSC_ERR_ARG_INCOMP,
               "-restart %s: the checkpoint's box is %g um long in direction %d, -domain_length "
               "gives %g um",
               path.c_str(), (double)c.domain_length[d], d, (double)box_length_[d]);
  PetscCheck(c.fluid_model < 0 || c.fluid_model == (PetscInt)fluid_params_.model, comm_,
             PETSC_ERR_ARG_INCOMP,
             "-restart %s: the checkpoint's -fluid_model is %s, the options give %s", path.c_str(),
             model_names[std::min<PetscInt>(std::max<PetscInt>(c.fluid_model, 0), 2)],
             model_names[fluid_params_.model]);
  PetscCheck(c.rod_count == (PetscInt)rods_.rods.size() && c.nodes == rods_.NumNodes(), comm_,
             PETSC_ERR_ARG_INCOMP,
             "-restart %s: the checkpoint has %" PetscInt_FMT " rods with %" PetscInt_FMT
             " nodes in all, the options give %zu rods with %" PetscInt_FMT " nodes",
             path.c_str(), c.rod_count, c.nodes, rods_.rods.size(), rods_.NumNodes());
  const std::vector<PetscScalar> here = RodParameters();
  for (size_t i = 0; i < c.rod_parameters.size(); ++i) {
    const size_t r = i / Checkpoint::kRodParameters, k = i % Checkpoint::kRodParameters;
    PetscCheck(c.rod_parameters[i] == here[i], comm_, PETSC_ERR_ARG_INCOMP,
               "-restart %s: rod %zu's -rod%zu_%s (or -rod_%s%s) is %g in the checkpoint, the "
               "options give %g",
               path.c_str(), r, r, rod_names[k], rod_names[k],
               k + 1 == Checkpoint::kRodParameters ? ", signed by -rod_handedness" : "",
               (double)c.rod_parameters[i], (double)here[i]);
  }
  for (size_t i = 0; i < c.hook_parameters.size(); ++i) {
    const size_t r = i / Checkpoint::kHookParameters, k = i % Checkpoint::kHookParameters;
    const RodMaterial &m = rods_.rods[r].material;
    const PetscScalar value[] = {(PetscScalar)m.hook_segments, m.hook_a1, m.hook_a2};
    static const char *const what[] = {"hook segments (-rod_hook_length / ds)", "hook_a1",
                                       "hook_a2"};
    PetscCheck(c.hook_parameters[i] == value[k], comm_, PETSC_ERR_ARG_INCOMP,
               "-restart %s: rod %zu's %s is %g in the checkpoint, the options give %g",
               path.c_str(), r, what[k], (double)c.hook_parameters[i], (double)value[k]);
  }
  for (int d = 0; d < 3; ++d) {
    const PetscInt here = have_grid_ ? grid_.n[d] : 0;
    PetscCheck(c.grid_n[d] == here, comm_, PETSC_ERR_ARG_INCOMP,
               "-restart %s: the checkpoint's grid has %" PetscInt_FMT
               " cells in direction %d, -grid_n gives %" PetscInt_FMT,
               path.c_str(), c.grid_n[d], d, here);
  }
  PetscCheck((c.markers > 0) == (bool)markers_.Enabled(), comm_, PETSC_ERR_ARG_INCOMP,
             "-restart %s: the checkpoint has %" PetscInt_FMT " markers but -markers is %s",
             path.c_str(), c.markers, markers_.Enabled() ? "given" : "not given");

  PetscInt n;
  PetscCall(VecGetSize(Y_, &n));
  c.state.resize(n);
  c.tip_phase.resize(rods_.rods.size() * (rods_.rods.size() - 1) / 2);
  c.motor_angle.resize(rods_.rods.size());
  c.fluid_velocity = fluid_ ? fluid_->StateVelocity() : nullptr;
  PetscCall(CheckpointReadData(comm_, path, c));
  PetscScalar *y;
  PetscCall(VecGetArray(Y_, &y));
  std::copy(c.state.begin(), c.state.end(), y);
  PetscCall(VecRestoreArray(Y_, &y));
  output_.TipPhase().assign(c.tip_phase.begin(), c.tip_phase.end());
  // A checkpoint of the spring (or from before the constraint) carries no forces: the
  // constraint then starts without them.
  if (repulsion_law_ && repulsion_params_.treatment == CONTACT_CONSTRAINT) {
    CarriedForces &carried = repulsion_law_->Carried();
    carried.clear();
    for (PetscInt i = 0; i < c.contact_pairs; ++i) {
      const double k = c.contact_forces[3 * i], l = c.contact_forces[3 * i + 1],
                   g = c.contact_forces[3 * i + 2];
      PetscCheck(k >= 0 && k < l && l < rods_.NumNodes() && k == (int)k && l == (int)l &&
                     rods_.RodOf((PetscInt)k) != rods_.RodOf((PetscInt)l) && g >= 0 &&
                     std::isfinite(g),
                 comm_, PETSC_ERR_FILE_UNEXPECTED,
                 "-restart %s: /contact_forces row %d (%g, %g, %g) is not a pair of nodes of "
                 "two rods with a force >= 0",
                 path.c_str(), (int)i, k, l, g);
      carried[{(int)k, (int)l}] = g;
    }
  }
  // Checkpoints from before /motor_angle existed hold prescribed motors only.
  if (c.motor_angle.empty())
    UpdateMotors(c.time, Y_);
  else
    motor_angle_.assign(c.motor_angle.begin(), c.motor_angle.end());
  std::vector<Eigen::Vector3d> X(c.markers);
  for (PetscInt k = 0; k < c.markers; ++k)
    X[k] = Eigen::Vector3d(c.marker_positions[3 * k], c.marker_positions[3 * k + 1],
                           c.marker_positions[3 * k + 2]);
  markers_.Restore(std::move(X), c.marker_seed_time, (size_t)c.marker_seedings);
  // A restart may change either interval (or start one the run had not): the next output or
  // checkpoint is then the first multiple of the new interval after the checkpoint's time (as
  // WriteDue counts it), not the old schedule's.
  const auto next = [&](PetscReal restored, PetscReal every) {
    const bool off = restored <= c.time + 1e-9 * every || restored > c.time + every * (1 + 1e-9);
    return every > 0 && off ? every * (std::floor(c.time / every + 1e-9) + 1) : restored;
  };
  next_output_ = next(c.next_output, params_.output_interval);
  next_checkpoint_ = next(c.next_checkpoint, params_.checkpoint_interval);
  PetscCall(TSSetTime(ts_, c.time));
  PetscCall(TSSetStepNumber(ts_, c.step));
  // An adaptive step continues from the controller's last step; a fixed one is -ts_dt, so a run
  // stopped as unstable can continue from its last good state with a smaller step.
  TSAdapt adapt;
  TSAdaptType adapt_type;
  PetscBool fixed;
  PetscCall(TSGetAdapt(ts_, &adapt));
  PetscCall(TSAdaptGetType(adapt, &adapt_type));
  PetscCall(PetscStrcmp(adapt_type, TSADAPTNONE, &fixed));
  if (!fixed) PetscCall(TSSetTimeStep(ts_, c.dt));
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::Run() {
  PetscFunctionBeginUser;
  if (help_only_) PetscFunctionReturn(0);
  PetscCall(TSGetStepNumber(ts_, &run_step0_));
  PetscCall(TSGetTime(ts_, &run_t0_));
  struct sigaction stop = {}, old_term, old_int;
  stop.sa_handler = RequestStop;
  stop.sa_flags = SA_RESTART;
  sigfillset(&stop.sa_mask);
  sigaction(SIGINT, nullptr, &old_int);
  catch_sigint = old_int.sa_handler != SIG_IGN;
  sigaction(SIGTERM, &stop, &old_term);
  if (catch_sigint) sigaction(SIGINT, &stop, nullptr);
  PetscCall(TSSolve(ts_, Y_));
  sigaction(SIGTERM, &old_term, nullptr);
  sigaction(SIGINT, &old_int, nullptr);
  TSConvergedReason reason;
  PetscCall(TSGetConvergedReason(ts_, &reason));
  if (reason < 0 && !Stopped()) {
    std::ostringstream msg;
    msg.precision(6);
    msg << "the step from t = " << t_prev_ << " s (step " << step_prev_ << ", dt " << dt_prev_
        << " s) failed: ";
    TS fast;
    PetscCall(MultirateGetFastTS(ts_, &fast));
    if (fast) {
      TSConvergedReason inner;
      PetscCall(TSGetConvergedReason(fast, &inner));
      msg << "its inner steps (-mri_ts_type) stopped with " << TSConvergedReasons[inner]
          << "; reduce -ts_dt, raise -ts_mri_substeps or lower -ts_mri_jacobian_lag";
    } else {
      msg << TSConvergedReasons[reason]
          << "; reduce -ts_dt, or let the step adapt (-ts_adapt_type basic "
             "-ts_max_snes_failures -1)";
    }
    stop_reason_ = msg.str();
  }
  PetscInt step;
  PetscReal t, dt;
  PetscCall(TSGetStepNumber(ts_, &step));
  PetscCall(TSGetTime(ts_, &t));
  PetscCall(TSGetTimeStep(ts_, &dt));
  if (signal_) {
    // The step in progress completed: its state is good, and what the monitor would write
    // after it is written now (with the velocities of its last right-hand side, which a
    // restart would not have).
    PetscCall(WriteDue(step, t, Y_));
    PetscCall(WriteCheckpoint(step, t, dt, Y_));
    PetscCall(Summarize("stopped", step, t, true));
  } else if (Stopped()) {
    motor_angle_ = motor_angle_prev_; // of the last good state, as Y_prev_
    PetscCall(WriteCheckpoint(step_prev_, t_prev_, dt_prev_, Y_prev_));
    PetscCall(Summarize("stopped", step_prev_, t_prev_, true));
  } else {
    if (last_output_step_ != step) PetscCall(WriteOutput(step, t, Y_)); // the final state
    PetscCall(Summarize("finished", step, t, false));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::Summarize(const char *status, PetscInt step, PetscReal t,
                                     bool checkpoint) {
  PetscFunctionBeginUser;
  const PetscInt steps = step - run_step0_;
  const double wall = MPI_Wtime() - run_wall0_, mean_dt = steps > 0 ? (t - run_t0_) / steps : 0;
  const std::string &dir = output_.Directory();
  std::ostringstream msg;
  msg << "flagella: " << status;
  if (Stopped()) msg << " (" << stop_reason_ << ")";
  msg.precision(6);
  msg << " at step " << step << ", t = " << t << " s\n  " << steps << " steps from t = " << run_t0_
      << " s, mean dt " << mean_dt << " s, wall time " << wall << " s\n  output in " << dir << "\n";
  if (checkpoint) msg << "  continue with -restart " << dir << "/checkpoint_" << step << ".h5\n";
  PetscCall(PetscPrintf(comm_, "%s", msg.str().c_str()));
  PetscCall(output_.WriteStatus(status, stop_reason_, step, t, checkpoint, steps, wall, mean_dt));
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::Destroy() {
  PetscFunctionBeginUser;
  PetscCall(output_.Close());
  PetscCall(TSDestroy(&ts_));
  if (split_) PetscCall(split_->Destroy());
  split_.reset();
  PetscCall(VecDestroy(&Y_));
  PetscCall(VecDestroy(&Y_prev_));
  if (fluid_) {
    PetscCall(coupling_.Destroy());
    PetscCall(fluid_->Destroy());
    fluid_.reset();
  }
  if (have_grid_) PetscCall(GridDestroy(grid_));
  have_grid_ = false;
  PetscFunctionReturn(0);
}

} // namespace flagella
