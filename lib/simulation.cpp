// A whole flagella run; the scheme is stated in simulation.hpp.
#include "simulation.hpp"

#include "diagnostics.hpp"
#include "fluid_output.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace flagella {

namespace {

const char *const FluidModelTypes[] = {"stokes",         "navier_stokes", "none",
                                       "FluidModelType", "FLUID_MODEL_",  nullptr};

// mkdir -p
bool MakeDirectories(const std::string &path) {
  std::string partial;
  std::stringstream in(path);
  std::string part;
  if (!path.empty() && path[0] == '/') partial = "/";
  while (std::getline(in, part, '/')) {
    if (part.empty()) continue;
    partial += part + "/";
    if (mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) return false;
  }
  return true;
}

} // namespace

PetscErrorCode Simulation::Setup(MPI_Comm comm) {
  PetscFunctionBeginUser;
  comm_ = comm;
  PetscCallMPI(MPI_Comm_rank(comm, &rank_));
  PetscCall(ReadOptions());
  PetscCall(SetupRods());
  PetscCall(SetupTimeStepper());
  PetscCall(SetupFluid());
  PetscCall(SetupMarkers());
  PetscCall(PetscOptionsHasHelp(nullptr, &help_only_));
  if (help_only_) PetscFunctionReturn(0); // -help lists the options; nothing is written
  PetscCall(CheckUnusedOptions());
  if (!params_.restart.empty()) PetscCall(ReadCheckpoint(params_.restart));
  PetscCall(OpenOutput());
  PetscFunctionReturn(0);
}

// The driver's own options.
PetscErrorCode Simulation::ReadOptions() {
  PetscEnum model = (PetscEnum)params_.model;
  char dir[PETSC_MAX_PATH_LEN], restart[PETSC_MAX_PATH_LEN] = "";
  MPI_Comm comm = comm_;
  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(dir, params_.output_dir.c_str(), sizeof(dir)));
  PetscOptionsBegin(comm, nullptr, "flagella: flexible bacterial flagella in a viscous fluid",
                    "Simulation");
  PetscCall(PetscOptionsEnum("-fluid_model",
                             "Fluid model: stokes, navier_stokes, or none (local drag)",
                             "Simulation", FluidModelTypes, model, &model, nullptr));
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
  params_.model = (FluidModelType)model;
  params_.output_dir = dir;
  params_.restart = restart;
  next_checkpoint_ = params_.checkpoint_interval;
  PetscCheck(params_.checkpoint_interval >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-checkpoint_interval must be non-negative (s), got %g",
             (double)params_.checkpoint_interval);
  PetscCheck(params_.rods >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-rods must be at least 1, got %" PetscInt_FMT, params_.rods);
  PetscCheck(params_.output_interval > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-output_interval must be positive (s), got %g", (double)params_.output_interval);
  PetscCheck(params_.max_strain > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-max_strain must be positive, got %g", (double)params_.max_strain);

  PetscFunctionReturn(0);
}

// Grid (unless there is no fluid), fluid parameters, rods and their initial state.
PetscErrorCode Simulation::SetupRods() {
  MPI_Comm comm = comm_;
  PetscFunctionBeginUser;
  // The grid options are read in every model: the spacing sets the default rod spacing h/2.
  std::array<PetscInt, 3> n;
  std::array<PetscReal, 3> &length = box_length_;
  PetscCall(GridSizeFromOptions(comm, nullptr, n, length));
  if (params_.model != FLUID_MODEL_NONE) {
    PetscCall(GridCreate(comm, n, length, grid_));
    have_grid_ = true;
  }
  PetscCall(FluidParamsFromOptions(comm, nullptr, fluid_params_));
  PetscCall(RodSetFromOptions(comm, params_.rods, length[0] / n[0], rods_));
  if (params_.model != FLUID_MODEL_NONE)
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
  if (params_.model == FLUID_MODEL_NONE) PetscCall(LocalDragFromOptions(comm, drag_));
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
  // Every type but the explicit ones integrates the local part of G implicitly (see
  // simulation.hpp); with no fluid that part is all of G.
  TSType type;
  PetscBool explicit_type = PETSC_FALSE;
  PetscCall(TSGetType(ts_, &type));
  for (const char *name : {TSEULER, TSRK, TSSSP})
    if (!explicit_type) PetscCall(PetscStrcmp(type, name, &explicit_type));
  split_ = !explicit_type && params_.model != FLUID_MODEL_NAVIER_STOKES;
  if (split_) {
    drag_problem_.rods = &rods_;
    drag_problem_.drag = &drag_;
    drag_problem_.function = OwnRate;
    drag_problem_.context = this;
    PetscCall(LocalDragCreateJacobian(PETSC_COMM_SELF, drag_problem_));
    // The system matrix: the within-rod pattern of L's Jacobian plus the blocks of loads
    // between rods, which come and go with the contacts. Its pattern is made anew at every
    // IJacobian (MatResetPreallocation), so that it, and LU's round-off, depend on the state
    // alone: a restart continues bit for bit. Room for 48 nodes in a position row.
    const PetscInt n = kRodNodeDof * rods_.NumNodes();
    std::vector<PetscInt> nnz(n);
    for (PetscInt i = 0; i < n; ++i) nnz[i] = 3 * kRodNodeDof + (i % kRodNodeDof < 3 ? 3 * 48 : 0);
    PetscCall(MatCreateSeqAIJ(PETSC_COMM_SELF, n, n, 0, nnz.data(), &jacobian_));
    PetscCall(MatSetOption(jacobian_, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE));
    PetscCall(VecDuplicate(Y_, &local_rate_));
    PetscCall(TSSetIFunction(ts_, nullptr, IFunction, this));
    PetscCall(TSSetIJacobian(ts_, jacobian_, jacobian_, IJacobian, this));
  }

  PetscFunctionReturn(0);
}

// The fluid model and its coupling to the rods.
PetscErrorCode Simulation::SetupFluid() {
  MPI_Comm comm = comm_;
  PetscFunctionBeginUser;
  PetscReal dt;
  PetscCall(TSGetTimeStep(ts_, &dt));
  if (params_.model != FLUID_MODEL_NONE) {
    if (params_.model == FLUID_MODEL_STOKES) {
      PetscCall(StokesModelCreate(grid_, fluid_params_, fluid_));
    } else {
      TSType type;
      TSAdapt adapt;
      TSAdaptType adapt_type;
      PetscBool euler, fixed;
      PetscCall(TSGetType(ts_, &type));
      PetscCall(PetscStrcmp(type, TSEULER, &euler));
      PetscCall(TSGetAdapt(ts_, &adapt));
      PetscCall(TSAdaptGetType(adapt, &adapt_type));
      PetscCall(PetscStrcmp(adapt_type, TSADAPTNONE, &fixed));
      PetscCheck(euler && fixed, comm, PETSC_ERR_ARG_INCOMP,
                 "-fluid_model navier_stokes runs the paper's scheme: it needs -ts_type euler "
                 "with a fixed step, got -ts_type %s with -ts_adapt_type %s",
                 type, adapt_type);
      // Every step has the fluid's fixed dt: the last one steps over -ts_max_time.
      PetscCall(TSSetExactFinalTime(ts_, TS_EXACTFINALTIME_STEPOVER));
      PetscCall(NavierStokesModelCreate(grid_, fluid_params_, dt, fluid_));
    }
    PetscCall(CouplingParamsFromOptions(comm, coupling_params_));
    PetscCall(coupling_.Setup(grid_, rods_, coupling_params_, fluid_.get()));
    if (params_.model == FLUID_MODEL_STOKES) PetscCall(SetupLocalMobility());
  }
  PetscFunctionReturn(0);
}

// The local part L of the Stokes model's G: the rod's own loads through the slip law plus the
// local mobility of the fluid (IBCoupling::LocalMobility, LocalDrag). It holds the stiff modes
// (stretch, shear and bending at the node scale, which move a node against its own drag); the
// hydrodynamic interaction beyond the node scale is in G - L. Explicit types never use it.
PetscErrorCode Simulation::SetupLocalMobility() {
  TSType type;
  PetscFunctionBeginUser;
  if (!split_) PetscFunctionReturn(0);
  PetscCall(TSGetType(ts_, &type));
  drag_.zeta_t = coupling_params_.alpha;
  drag_.zeta_r = coupling_params_.beta;
  drag_.axial_rotation = true;
  PetscReal ds = PETSC_MAX_REAL;
  for (const RodParams &rod : rods_.rods) ds = std::min(ds, rod.ds);
  PetscCall(coupling_.LocalMobility(ds, &drag_.mobility_t, &drag_.mobility_r));
  drag_.mobility_t *= coupling_params_.local_mobility_scale;
  drag_.mobility_r *= coupling_params_.local_mobility_scale;
  PetscCall(PetscPrintf(comm_,
                        "flagella: -ts_type %s integrates the local coupling implicitly: "
                        "mobility m_t = %.4g um/(g s), m_r = %.4g 1/(g um s)\n",
                        type, (double)drag_.mobility_t, (double)drag_.mobility_r));
  if (rods_.rods.size() >= 2 && coupling_params_.contact_mobility == CONTACT_MOBILITY_NEAR_FIELD) {
    PetscReal fit_error;
    PetscCall(coupling_.MeasureNearField(&near_field_, &fit_error));
    const Eigen::Vector3d D(coupling_params_.repulsion.distance, 0, 0);
    const Eigen::Matrix3d M0 = near_field_.Fitted(Eigen::Vector3d::Zero()),
                          MD = near_field_.Fitted(D);
    PetscCall(PetscPrintf(comm_,
                          "flagella: the repulsion moves the nodes within %.4g um also by the "
                          "fluid's near field: M(0) = %.4g um/(g s), M(D) = %.4g along, %.4g "
                          "across (fitted within %.2g of M(0))\n",
                          near_field_.radius, M0(0, 0), MD(0, 0), MD(1, 1), (double)fit_error));
  }
  PetscFunctionReturn(0);
}

// Tracer markers and their first seeding.
PetscErrorCode Simulation::SetupMarkers() {
  MPI_Comm comm = comm_;
  PetscFunctionBeginUser;
  PetscCall(MarkerSeedingFromOptions(comm, {box_length_[0], box_length_[1], box_length_[2]},
                                     markers_enabled_, seeding_));
  PetscCheck(!params_.output_fluid || have_grid_, comm, PETSC_ERR_ARG_INCOMP,
             "-output_fluid needs a fluid; -fluid_model none has none");
  PetscCheck(!markers_enabled_ || have_grid_, comm, PETSC_ERR_ARG_INCOMP,
             "-markers needs a fluid to move in; -fluid_model none has none");
  if (markers_enabled_)
    SeedMarkers(seeding_, {box_length_[0], box_length_[1], box_length_[2]}, 0, markers_X_,
                markers_seed_time_);
  PetscFunctionReturn(0);
}

// The output directory, the resolved options, and the series and CSV files (continued on a
// restart).
PetscErrorCode Simulation::OpenOutput() {
  MPI_Comm comm = comm_;
  PetscFunctionBeginUser;
  int made = rank_ == 0 ? (MakeDirectories(params_.output_dir) ? 0 : errno) : 0;
  PetscCallMPI(MPI_Bcast(&made, 1, MPI_INT, 0, comm));
  PetscCheck(made == 0, comm, PETSC_ERR_FILE_OPEN,
             "-output_dir %s: cannot create the directory (%s)", params_.output_dir.c_str(),
             std::strerror(made));
  PetscViewer viewer;
  PetscCall(PetscViewerASCIIOpen(comm, (params_.output_dir + "/options.txt").c_str(), &viewer));
  PetscCall(PetscOptionsView(nullptr, viewer));
  PetscCall(PetscViewerDestroy(&viewer));
  // The rods as resolved (ds rounded so that the length is exact, handedness as a sign).
  PetscCall(RodSetView(rods_, PETSC_VIEWER_STDOUT_(comm)));
  rods_series_ = TimeSeriesIndex(params_.output_dir + "/rods.pvd");
  markers_series_ = TimeSeriesIndex(params_.output_dir + "/markers.pvd");
  fluid_series_ = TimeSeriesIndex(params_.output_dir + "/fluid.pvd");
  if (!params_.restart.empty()) {
    PetscInt step;
    PetscReal t;
    PetscCall(TSGetStepNumber(ts_, &step));
    PetscCall(TSGetTime(ts_, &t));
    PetscCall(RestoreOutputIndex(step, t));
  }
  if (rank_ == 0) {
    const bool append = !params_.restart.empty();
    const std::string rods_csv = params_.output_dir + "/rods.csv";
    PetscCall(PetscFOpen(PETSC_COMM_SELF, rods_csv.c_str(), append ? "a" : "w", &rods_csv_));
    if (!append)
      PetscCall(PetscFPrintf(PETSC_COMM_SELF, rods_csv_,
                             "step,time,rod,max_stretch,max_shear,energy,motor_torque,motor_power,"
                             "helix_radius,helix_pitch,wave_speed\n"));
    if (rods_.rods.size() >= 2) {
      const std::string pairs_csv = params_.output_dir + "/pairs.csv";
      PetscCall(PetscFOpen(PETSC_COMM_SELF, pairs_csv.c_str(), append ? "a" : "w", &pairs_csv_));
      if (!append)
        PetscCall(
            PetscFPrintf(PETSC_COMM_SELF, pairs_csv_,
                         "step,time,rod_a,rod_b,distal_separation,linking_number,tip_phase\n"));
    }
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
  if (sim->params_.model == FLUID_MODEL_NONE) {
    if (sim->split_)
      PetscCall(VecZeroEntries(Ydot)); // G is all implicit
    else
      PetscCall(LocalDragRHS(sim->rods_, sim->drag_, t, Y, Ydot));
  } else {
    PetscReal dt;
    PetscCall(TSGetTimeStep(ts, &dt));
    PetscCall(sim->coupling_.RHS(t, dt, Y, Ydot));
    if (sim->split_) {
      PetscCall(SplitRate(sim, t, Y, sim->local_rate_));
      PetscCall(VecAXPY(Ydot, -1, sim->local_rate_));
    }
  }
  PetscFunctionReturn(0);
}

// L(t, Y): the loads of every law of the coupling through the local mobility, those between
// rods (repulsion) through the slip alone; with no fluid, the drag model. The motor nodes are taken
// from Y, not from their motors at t, so that L depends on t only through the motor rate (the
// Rosenbrock types assume that the implicit part depends on t weakly; they lose an order
// otherwise).
PetscErrorCode Simulation::LocalRate(void *ctx, PetscReal t, Vec Y, Vec L) {
  return static_cast<Simulation *>(ctx)->Rate(t, Y, L, true);
}

// L without the loads between rods: what the coloring differentiates, within each rod
// (IJacobian adds the loads between rods).
PetscErrorCode Simulation::OwnRate(void *ctx, PetscReal t, Vec Y, Vec L) {
  return static_cast<Simulation *>(ctx)->Rate(t, Y, L, false);
}

PetscErrorCode Simulation::Rate(PetscReal t, Vec Y, Vec L, bool between) {
  PetscFunctionBeginUser;
  if (params_.model == FLUID_MODEL_NONE) {
    PetscCall(LocalDragRHS(rods_, drag_, t, Y, L));
  } else {
    PetscCall(RodStateGetNodes(rods_, Y, local_nodes_));
    coupling_.LawLoads(t, local_nodes_, local_loads_, between_loads_);
    PetscCall(LocalDragRates(rods_, drag_, t, local_nodes_, local_loads_, L,
                             between ? &between_loads_ : nullptr));
  }
  PetscFunctionReturn(0);
}

// L(t, Y): LocalRate with the near-field mobility of the loads between rods added
// (near_field.hpp, -ib_contact_mobility near_field): they move every node within the kernel's
// reach as the fluid near them does. IJacobian adds its Jacobian.
PetscErrorCode Simulation::SplitRate(void *ctx, PetscReal t, Vec Y, Vec L) {
  auto *sim = static_cast<Simulation *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(LocalRate(ctx, t, Y, L));
  if (sim->near_field_.radius == 0) PetscFunctionReturn(0);
  // LocalRate left the nodes and the loads between rods of Y in local_nodes_, between_loads_.
  sim->FlattenContact();
  std::vector<Eigen::Vector3d> &V = sim->contact_V_;
  V.assign(sim->contact_X_.size(), Eigen::Vector3d::Zero());
  std::vector<int> sources;
  for (int k = 0; k < (int)V.size(); ++k)
    if (sim->contact_f_[k].squaredNorm() > 0) sources.push_back(k);
  AddNearFieldVelocities(sim->near_field_, sim->contact_X_, sources, sim->contact_f_, V);
  PetscScalar *l;
  PetscCall(VecGetArray(L, &l));
  for (size_t k = 0; k < V.size(); ++k)
    if (!sim->IsMotorNode((PetscInt)k))
      for (int c = 0; c < 3; ++c) l[kRodNodeDof * k + c] += V[k][c];
  PetscCall(VecRestoreArray(L, &l));
  PetscFunctionReturn(0);
}

// contact_X_, contact_f_: the nodes of local_nodes_ and the forces of between_loads_, over all
// rods in order; the motor nodes' forces are zero unless they are spread (-motor_reaction).
void Simulation::FlattenContact() {
  contact_X_.clear(), contact_f_.clear();
  const bool spread_motor = coupling_params_.motor_reaction == MOTOR_REACTION_SPREAD;
  for (size_t r = 0; r < local_nodes_.size(); ++r)
    for (size_t k = 0; k < local_nodes_[r].size(); ++k) {
      contact_X_.push_back(local_nodes_[r].X[k]);
      contact_f_.push_back(k > 0 || spread_motor ? between_loads_[r].f[k]
                                                 : Eigen::Vector3d::Zero().eval());
    }
}

// B -= d V/d X of the near-field velocity of SplitRate at the nodes in local_nodes_, from the
// repulsion's blocks in cross_blocks_; the motor nodes do not move.
PetscErrorCode Simulation::AddNearFieldJacobian(PetscReal t, Mat B) {
  PetscFunctionBeginUser;
  coupling_.LawLoads(t, local_nodes_, local_loads_, between_loads_);
  FlattenContact();
  const bool spread_motor = coupling_params_.motor_reaction == MOTOR_REACTION_SPREAD;
  near_sources_.clear();
  for (const CrossRodBlock &b : cross_blocks_)
    if (spread_motor || !IsMotorNode(b.k)) near_sources_.push_back(b);
  NearFieldJacobian(near_field_, contact_X_, contact_f_, near_sources_, near_blocks_);
  for (const CrossRodBlock &b : near_blocks_) {
    if (IsMotorNode(b.k)) continue;
    const Eigen::Matrix<PetscScalar, 3, 3, Eigen::RowMajor> value = -b.dfdx;
    PetscInt rows[3], cols[3];
    for (int c = 0; c < 3; ++c) rows[c] = kRodNodeDof * b.k + c, cols[c] = kRodNodeDof * b.l + c;
    PetscCall(MatSetValues(B, 3, rows, 3, cols, value.data(), ADD_VALUES));
  }
  PetscFunctionReturn(0);
}

bool Simulation::IsMotorNode(PetscInt k) const {
  return std::binary_search(rods_.offset.begin(), rods_.offset.end() - 1, k);
}

// F(t, Y, Ydot) = Ydot - L(t, Y), the implicit part of the split.
PetscErrorCode Simulation::IFunction(TS, PetscReal t, Vec Y, Vec Ydot, Vec F, void *ctx) {
  PetscFunctionBeginUser;
  PetscCall(SplitRate(ctx, t, Y, F));
  PetscCall(VecAYPX(F, -1, Ydot));
  PetscFunctionReturn(0);
}

// dF/dY + shift dF/dYdot = shift I - dL/dY.
PetscErrorCode Simulation::IJacobian(TS, PetscReal t, Vec Y, Vec, PetscReal shift, Mat A, Mat B,
                                     void *ctx) {
  auto *sim = static_cast<Simulation *>(ctx);
  PetscFunctionBeginUser;
  Mat J = sim->drag_problem_.J;
  PetscCall(LocalDragComputeJacobian(sim->drag_problem_, t, Y, J));
  // B = shift I - J, on an empty pattern.
  PetscCall(MatResetPreallocation(B));
  PetscInt n;
  PetscCall(MatGetSize(J, &n, nullptr));
  std::vector<PetscScalar> &row = sim->jacobian_row_;
  for (PetscInt i = 0; i < n; ++i) {
    PetscInt ncols;
    const PetscInt *cols;
    const PetscScalar *vals;
    PetscCall(MatGetRow(J, i, &ncols, &cols, &vals));
    row.resize(ncols);
    for (PetscInt j = 0; j < ncols; ++j) row[j] = (cols[j] == i ? shift : 0) - vals[j];
    PetscCall(MatSetValues(B, 1, &i, ncols, cols, row.data(), ADD_VALUES));
    PetscCall(MatRestoreRow(J, i, &ncols, &cols, &vals));
  }
  if (sim->params_.model == FLUID_MODEL_STOKES) {
    // - d L_X/d X of the loads between rods: the slip mobility of the row's node (loads
    // between rods move by the slip alone) times d f_k/d X_l, and times the self block
    // d f_k/d X_k = -d f_k/d X_l of each pair (RepulsionJacobian).
    const RodSet &rods = sim->rods_;
    std::vector<CrossRodBlock> &blocks = sim->cross_blocks_;
    PetscCall(RodStateGetNodes(rods, Y, sim->local_nodes_));
    // The velocities of the last right-hand side (in a Rosenbrock step, the one at Y)
    // predict which pairs the step closes.
    PetscReal dt;
    PetscCall(TSGetTimeStep(sim->ts_, &dt));
    std::vector<Eigen::Vector3d> &V = sim->node_velocity_;
    V.clear();
    for (const RodVelocities &v : sim->coupling_.Velocities())
      V.insert(V.end(), v.V.begin(), v.V.end());
    sim->coupling_.CrossRodJacobian(t, dt, sim->local_nodes_,
                                    (PetscInt)V.size() == rods.NumNodes() ? &V : nullptr, blocks);
    for (const CrossRodBlock &b : blocks) {
      size_t r = 0;
      while (r + 1 < rods.rods.size() && rods.offset[r + 1] <= b.k) ++r;
      if (b.k == rods.offset[r]) continue; // a motor node does not move
      const PetscReal mobility = 1 / (sim->drag_.zeta_t * rods.rods[r].ds);
      const Eigen::Matrix<PetscScalar, 3, 3, Eigen::RowMajor> value = -mobility * b.dfdx,
                                                              self = -value;
      PetscInt rows[3], cols[3];
      for (int c = 0; c < 3; ++c) rows[c] = kRodNodeDof * b.k + c, cols[c] = kRodNodeDof * b.l + c;
      PetscCall(MatSetValues(B, 3, rows, 3, cols, value.data(), ADD_VALUES));
      PetscCall(MatSetValues(B, 3, rows, 3, rows, self.data(), ADD_VALUES));
    }
    if (sim->near_field_.radius > 0) PetscCall(sim->AddNearFieldJacobian(t, B));
  }
  PetscCall(MatAssemblyBegin(B, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(B, MAT_FINAL_ASSEMBLY));
  if (A != B) {
    PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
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
  if (sim->markers_enabled_ && !sim->Stopped()) PetscCall(sim->MoveMarkers(t, t - sim->t_prev_));
  if (sim->Stopped()) PetscCall(TSSetConvergedReason(ts, TS_CONVERGED_USER));
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::MoveMarkers(PetscReal t, PetscReal dt) {
  PetscFunctionBeginUser;
  // Forward Euler with the velocity of the step's last right-hand side.
  PetscCall(InterpolatePoints(grid_, (int)coupling_params_.kernel_width, Staggering::Face,
                              coupling_.FluidVelocity(), markers_X_, markers_U_));
  for (size_t k = 0; k < markers_X_.size(); ++k) markers_X_[k] += dt * markers_U_[k];
  const std::array<double, 3> box = {grid_.length[0], grid_.length[1], grid_.length[2]};
  while (next_seeding_ < seeding_.times.size() && t >= seeding_.times[next_seeding_]) {
    SeedMarkers(seeding_, box, t, markers_X_, markers_seed_time_);
    ++next_seeding_;
  }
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
  if (t >= sim->next_output_ - 1e-9 * sim->params_.output_interval) {
    PetscCall(sim->WriteOutput(step, t, Y));
    while (sim->next_output_ <= t + 1e-9 * sim->params_.output_interval)
      sim->next_output_ += sim->params_.output_interval;
  }
  const PetscReal every = sim->params_.checkpoint_interval;
  if (every > 0 && step > 0 && t >= sim->next_checkpoint_ - 1e-9 * every) {
    while (sim->next_checkpoint_ <= t + 1e-9 * every) sim->next_checkpoint_ += every;
    PetscReal dt;
    PetscCall(TSGetTimeStep(ts, &dt));
    PetscCall(sim->WriteCheckpoint(step, t, dt, Y));
  }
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

PetscErrorCode Simulation::WriteOutput(PetscInt step, PetscReal t, Vec Y) {
  static PetscLogStage stage = -1;
  PetscFunctionBeginUser;
  if (stage < 0) PetscCall(PetscLogStageRegister("Output", &stage));
  PetscCall(PetscLogStagePush(stage));
  PetscCall(RodStateGetNodes(rods_, Y, nodes_));
  velocities_.resize(nodes_.size());
  if (params_.model == FLUID_MODEL_NONE) {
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
  } else {
    coupling_.ComputeLoads(t, nodes_, loads_);
    // The velocities of the last right-hand side (zero before the first step).
    for (size_t r = 0; r < nodes_.size(); ++r) {
      const auto &last = coupling_.Velocities();
      velocities_[r].V =
          r < last.size() && last[r].V.size() == nodes_[r].size()
              ? last[r].V
              : std::vector<Eigen::Vector3d>(nodes_[r].size(), Eigen::Vector3d::Zero());
    }
  }
  if (rank_ == 0) {
    PetscCall(WriteRodFiles(step, t));
    PetscCall(WriteDiagnostics(step, t));
  }
  if (params_.output_fluid) {
    // The fluid of the last right-hand side (at rest before the first step).
    std::string name;
    Vec p;
    PetscCall(fluid_->Pressure(&p));
    PetscCall(WriteFluidFields(grid_, coupling_.FluidVelocity(), p, params_.output_dir,
                               "fluid_" + std::to_string(step), &name));
    if (rank_ == 0) {
      fluid_series_.Add(t, name);
      PetscCheck(fluid_series_.Write(), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
                 "cannot write %s/fluid.pvd", params_.output_dir.c_str());
    }
  }
  PetscCall(PetscLogStagePop());
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::WriteRodFiles(PetscInt step, PetscReal t) {
  PetscFunctionBeginUser;
  RodPolyData data;
  std::vector<Eigen::Vector3d> D[3], f, n, V;
  std::vector<double> strain;
  for (size_t r = 0; r < nodes_.size(); ++r) {
    const RodParams &rod = rods_.rods[r];
    const size_t M = nodes_[r].size();
    for (size_t k = 0; k < M; ++k) {
      data.X.push_back(nodes_[r].X[k]);
      data.rod.push_back((int)r);
      const Eigen::Matrix3d triad = TriadFromQuaternion(nodes_[r].q[k]);
      for (int i = 0; i < 3; ++i) D[i].push_back(triad.col(i));
      f.push_back(loads_[r].f[k]);
      n.push_back(loads_[r].n[k]);
      V.push_back(velocities_[r].V[k]);
      // Segment k, k+1 (the last node repeats the last segment).
      const size_t j = std::min(k, M - 2);
      const HalfPoint hp = ComputeHalfPoint(rod.material, rod.ds, nodes_[r].X[j],
                                            nodes_[r].X[j + 1], nodes_[r].q[j], nodes_[r].q[j + 1]);
      strain.push_back(hp.strain.cwiseAbs().maxCoeff());
    }
  }
  data.vectors = {{"D1", D[0]}, {"D2", D[1]},  {"D3", D[2]},
                  {"force", f}, {"torque", n}, {"velocity", V}};
  data.scalars = {{"strain", strain}};
  const std::string name = "rods_" + std::to_string(step) + ".vtp";
  PetscCheck(WriteRodPolyData(params_.output_dir + "/" + name, data), PETSC_COMM_SELF,
             PETSC_ERR_FILE_WRITE, "cannot write %s/%s", params_.output_dir.c_str(), name.c_str());
  rods_series_.Add(t, name);
  PetscCheck(rods_series_.Write(), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
             "cannot write %s/rods.pvd", params_.output_dir.c_str());
  if (markers_enabled_) {
    const std::string markers = "markers_" + std::to_string(step) + ".vtp";
    PetscCheck(
        WriteMarkerPolyData(params_.output_dir + "/" + markers, markers_X_, markers_seed_time_) &&
            (markers_series_.Add(t, markers), markers_series_.Write()),
        PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "cannot write %s/%s", params_.output_dir.c_str(),
        markers.c_str());
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::WriteDiagnostics(PetscInt step, PetscReal t) {
  PetscFunctionBeginUser;
  for (size_t r = 0; r < nodes_.size(); ++r) {
    const RodParams &rod = rods_.rods[r];
    const size_t M = nodes_[r].size();
    const RodMaxStrain s = MaxStrains(rod.material, rod.ds, nodes_[r]);
    const Eigen::Vector3d axis = TriadFromQuaternion(rod.motor->Orientation(t)).col(2);
    // The motor holds node 0 and takes its load: it applies -n_0 to the rod.
    const double torque = -loads_[r].n[0].dot(axis);
    const double power = torque * rod.motor->AngularVelocity(t).dot(axis) + 0.0; // no -0
    const HelicalWave w = MeasureHelicalWave(nodes_[r].X, velocities_[r].V, M / 2, M - 1);
    PetscCall(PetscFPrintf(PETSC_COMM_SELF, rods_csv_,
                           "%" PetscInt_FMT ",%.9e,%zu,%.6e,%.6e,%.9e,%.9e,%.9e,%.6e,%.6e,%.6e\n",
                           step, (double)t, r, s.stretch, std::max(s.shear1, s.shear2),
                           ElasticEnergy(rod.material, rod.ds, nodes_[r]), torque, power, w.radius,
                           w.pitch, w.speed));
  }
  size_t pair = 0;
  for (size_t a = 0; a < nodes_.size(); ++a)
    for (size_t b = a + 1; b < nodes_.size(); ++b, ++pair) {
      const auto axis = [&](size_t r) {
        return TriadFromQuaternion(rods_.rods[r].motor->Orientation(t)).col(2).eval();
      };
      const double phase = Azimuth(nodes_[a].X.back(), nodes_[a].X[0], axis(a)) -
                           Azimuth(nodes_[b].X.back(), nodes_[b].X[0], axis(b));
      if (pair >= tip_phase_.size()) tip_phase_.push_back(phase);
      // Unwrap: continue from the previous output by the nearest multiple of 2 pi.
      const double two_pi = 2 * std::acos(-1.0);
      tip_phase_[pair] = phase + two_pi * std::round((tip_phase_[pair] - phase) / two_pi);
      PetscCall(PetscFPrintf(PETSC_COMM_SELF, pairs_csv_,
                             "%" PetscInt_FMT ",%.9e,%zu,%zu,%.6e,%.6e,%.6e\n", step, (double)t, a,
                             b, DistalSeparation(nodes_[a].X, nodes_[b].X),
                             LinkingNumber(nodes_[a].X, nodes_[b].X), tip_phase_[pair]));
    }
  std::fflush(rods_csv_);
  if (pairs_csv_) std::fflush(pairs_csv_);
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::Run() {
  PetscFunctionBeginUser;
  if (help_only_) PetscFunctionReturn(0);
  PetscCall(TSSolve(ts_, Y_));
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
  if (Stopped()) {
    PetscCall(PetscPrintf(comm_, "flagella: %s\n", stop_reason_.c_str()));
    PetscCall(WriteCheckpoint(step_prev_, t_prev_, dt_prev_, Y_prev_));
    PetscCall(PetscPrintf(comm_,
                          "flagella: the last stable state (step %" PetscInt_FMT
                          ", t = %g s) is in %s/checkpoint_%" PetscInt_FMT ".h5\n",
                          step_prev_, (double)t_prev_, params_.output_dir.c_str(), step_prev_));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::Destroy() {
  PetscFunctionBeginUser;
  if (rods_csv_) PetscCall(PetscFClose(PETSC_COMM_SELF, rods_csv_));
  if (pairs_csv_) PetscCall(PetscFClose(PETSC_COMM_SELF, pairs_csv_));
  rods_csv_ = pairs_csv_ = nullptr;
  PetscCall(TSDestroy(&ts_));
  PetscCall(LocalDragProblemDestroy(drag_problem_));
  PetscCall(VecDestroy(&Y_));
  PetscCall(VecDestroy(&Y_prev_));
  PetscCall(VecDestroy(&local_rate_));
  PetscCall(MatDestroy(&jacobian_));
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
