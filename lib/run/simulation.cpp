// A whole flagella run: set-up, the TS callbacks, checkpoints (the scheme is in simulation.hpp).
#include "run/simulation.hpp"

#include "grid/log_stage.hpp"
#include "io/checkpoint.hpp"
#include "rod/diagnostics.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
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
      "-checkpoint_keep", "Keep only the latest N checkpoints in -output_dir; 0 keeps all",
      "Simulation", params_.checkpoint_keep, &params_.checkpoint_keep, nullptr));
  PetscCall(PetscOptionsString("-restart", "Continue the run from this checkpoint file",
                               "Simulation", restart, restart, sizeof(restart), nullptr));
  PetscCall(PetscOptionsBool("-output_fluid",
                             "Write velocity, vorticity and pressure at the cell centres at output "
                             "times (fluid.pvd)",
                             "Simulation", params_.output_fluid, &params_.output_fluid, nullptr));
  PetscCall(PetscOptionsBool("-allow_unused_options",
                             "Run even if some given options are never used", "Simulation",
                             params_.allow_unused, &params_.allow_unused, nullptr));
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
  PetscCheck(params_.rods >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-rods must be at least 1, got %" PetscInt_FMT, params_.rods);
  PetscCheck(params_.output_interval > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-output_interval must be positive (s), got %g", (double)params_.output_interval);
  PetscCheck(params_.max_strain > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-max_strain must be positive, got %g", (double)params_.max_strain);

  PetscCall(GridSizeFromOptions(comm, nullptr, grid_n_, box_length_));
  PetscCall(FluidParamsFromOptions(comm, nullptr, fluid_params_));
  PetscCall(CouplingParamsFromOptions(comm, coupling_params_));
  PetscCall(RepulsionParamsFromOptions(comm, repulsion_params_));
  PetscCall(SplitParamsFromOptions(comm, split_params_));
  PetscCall(LocalDragFromOptions(comm, drag_));
  PetscCall(markers_.Setup(comm, {box_length_[0], box_length_[1], box_length_[2]}));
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
  PetscCall(RodSetFromOptions(comm, params_.rods, length[0] / grid_n_[0], rods_));
  if (have_grid_)
    for (size_t r = 0; r < rods_.rods.size(); ++r) {
      // Rod positions are not wrapped: a rod must start inside the periodic box.
      const RodParams &rod = rods_.rods[r];
      const Eigen::Vector3d axis = TriadFromQuaternion(rod.motor->Orientation(0)).col(2);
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
  PetscCall(VecDuplicate(Y_, &Y_prev_));
  PetscFunctionReturn(0);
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
  // The linear systems of the implicit types are small and sparse (7 unknowns a node): LU of
  // the IJacobian as the preconditioner by default, so GMRES converges in one iteration when the
  // operator is that matrix (-pc_type chooses another; with -snes_mf_operator the operator is
  // the whole G).
  SNES snes;
  KSP ksp;
  PC pc;
  PetscCall(TSGetSNES(ts_, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCLU));
  PetscCall(TSSetFromOptions(ts_));
  PetscReal dt;
  PetscCall(TSGetTimeStep(ts_, &dt));
  PetscCheck(dt > 0 && std::isfinite(dt), comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_dt must be positive (s), got %g", (double)dt);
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
    if (rods_.rods.size() >= 2)
      coupling_.RegisterLoadLaw(std::make_unique<RepulsionLoadLaw>(repulsion_params_));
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
  PetscCall(TSGetTime(ts, &sim->t_prev_));
  PetscCall(TSGetTimeStep(ts, &sim->dt_prev_));
  PetscCall(TSGetStepNumber(ts, &sim->step_prev_));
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
  PetscCall(sim->CheckState(step, t, Y));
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

PetscErrorCode Simulation::CheckState(PetscInt step, PetscReal t, Vec Y) {
  PetscFunctionBeginUser;
  PetscCall(RodStateGetNodes(rods_, Y, nodes_));
  std::ostringstream why;
  for (size_t r = 0; r < nodes_.size() && why.str().empty(); ++r) {
    for (size_t k = 0; k < nodes_[r].size(); ++k)
      if (!nodes_[r].X[k].allFinite() || !nodes_[r].q[k].coeffs().allFinite()) {
        why << "rod " << r << " node " << k << " has a non-finite position or orientation";
        break;
      }
    if (!why.str().empty()) break;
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
    PetscCall(output_.WriteRods(step, t, nodes_, loads_, velocities_));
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
  PetscCall(VecGetSize(Y, &n));
  PetscCall(VecGetArrayRead(Y, &y));
  c.state.assign(y, y + n);
  PetscCall(VecRestoreArrayRead(Y, &y));
  const std::vector<double> &phase = output_.TipPhase();
  c.tip_phase.assign(phase.begin(), phase.end());
  c.tip_phase.resize(rods_.rods.size() * (rods_.rods.size() - 1) / 2, 0.0);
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
        name.find_first_not_of("0123456789", 11) == 11 + digits)
      found.emplace(std::stoll(name.substr(11, digits)), entry.path());
  }
  found.erase(written);
  PetscInt others = params_.checkpoint_keep - 1; // besides the one just written
  for (auto it = found.rbegin(); it != found.rend(); ++it)
    if (others-- <= 0) std::filesystem::remove(it->second, ec);
}

// The header's checks against the options, then the data.
PetscErrorCode Simulation::ReadCheckpoint(const std::string &path) {
  Checkpoint c;
  PetscFunctionBeginUser;
  PetscCall(CheckpointReadHeader(comm_, path, c));
  PetscCheck(c.rod_count == (PetscInt)rods_.rods.size() && c.nodes == rods_.NumNodes(), comm_,
             PETSC_ERR_ARG_INCOMP,
             "-restart %s: the checkpoint has %" PetscInt_FMT " rods with %" PetscInt_FMT
             " nodes in all, the options give %zu rods with %" PetscInt_FMT " nodes",
             path.c_str(), c.rod_count, c.nodes, rods_.rods.size(), rods_.NumNodes());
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
  c.fluid_velocity = fluid_ ? fluid_->StateVelocity() : nullptr;
  PetscCall(CheckpointReadData(comm_, path, c));
  PetscScalar *y;
  PetscCall(VecGetArray(Y_, &y));
  std::copy(c.state.begin(), c.state.end(), y);
  PetscCall(VecRestoreArray(Y_, &y));
  output_.TipPhase().assign(c.tip_phase.begin(), c.tip_phase.end());
  std::vector<Eigen::Vector3d> X(c.markers);
  for (PetscInt k = 0; k < c.markers; ++k)
    X[k] = Eigen::Vector3d(c.marker_positions[3 * k], c.marker_positions[3 * k + 1],
                           c.marker_positions[3 * k + 2]);
  markers_.Restore(std::move(X), c.marker_seed_time, (size_t)c.marker_seedings);
  next_output_ = c.next_output;
  next_checkpoint_ = c.next_checkpoint;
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
        << " s) failed: " << TSConvergedReasons[reason]
        << "; reduce -ts_dt, or let the step adapt (-ts_adapt_type basic "
           "-ts_max_snes_failures -1)";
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
