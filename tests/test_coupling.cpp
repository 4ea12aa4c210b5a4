// The IB coupling and the whole driver: force balance of the spread field, symmetries of the
// dynamics (translation by whole cells, mirror image), solver and rank-count independence,
// and the direction of the helical wave of a single flagellum.
#include "rod/diagnostics.hpp"
#include "run/simulation.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

using namespace flagella;
using Eigen::Vector3d;

namespace {

// A PETSc or flagella call that must succeed: ASSERT where the function may return early,
// EXPECT in functions that return a value.
#define PETSC_OK(call) ASSERT_EQ((call), 0)
#define PETSC_EXPECT_OK(call) EXPECT_EQ((call), 0)

// Scene used by most tests: a short rod in a small box, FFT Stokes, a few explicit steps.
const char *kSmallScene = "-grid_n 16 -domain_length 4 -rods 1 -rod_length 1.5 "
                          "-rod0_motor_position 2,2,1 -rod0_motor_frequency 100 "
                          "-fluid_solver fft -ts_type euler -ts_dt 5e-7 -ts_max_time 2e-4 "
                          "-output_interval 1e-4";

std::string TempDir() {
  char tmpl[] = "/tmp/flagella_coupling_XXXXXX";
  return std::string(mkdtemp(tmpl));
}

// A new temporary directory, the same on every rank of comm.
std::string SharedTempDir(MPI_Comm comm) {
  PetscMPIInt rank;
  MPI_Comm_rank(comm, &rank);
  std::string dir = rank == 0 ? TempDir() : std::string();
  int length = (int)dir.size();
  MPI_Bcast(&length, 1, MPI_INT, 0, comm);
  dir.resize(length);
  MPI_Bcast(dir.data(), length, MPI_CHAR, 0, comm);
  return dir;
}

// Removes a SharedTempDir once every rank is done with it.
void RemoveSharedTempDir(MPI_Comm comm, const std::string &dir) {
  PetscMPIInt rank;
  MPI_Barrier(comm);
  MPI_Comm_rank(comm, &rank);
  if (rank == 0) std::filesystem::remove_all(dir);
}

// Runs a scene on `comm` from options and returns the final rods.
std::vector<RodNodes> RunScene(MPI_Comm comm, const std::string &options) {
  const std::string dir = SharedTempDir(comm);
  PETSC_EXPECT_OK(PetscOptionsClear(nullptr));
  PETSC_EXPECT_OK(PetscOptionsInsertString(nullptr, (options + " -output_dir " + dir).c_str()));
  Simulation sim;
  std::vector<RodNodes> nodes;
  EXPECT_EQ(sim.Setup(comm), 0);
  EXPECT_EQ(sim.Run(), 0);
  EXPECT_FALSE(sim.Stopped()) << sim.StopReason();
  PETSC_EXPECT_OK(RodStateGetNodes(sim.Rods(), sim.State(), nodes));
  PETSC_EXPECT_OK(sim.Destroy());
  PETSC_EXPECT_OK(PetscOptionsClear(nullptr));
  RemoveSharedTempDir(comm, dir);
  return nodes;
}

double MaxPositionDifference(const std::vector<RodNodes> &a, const std::vector<RodNodes> &b,
                             const Vector3d &shift = Vector3d::Zero()) {
  double d = 0;
  for (size_t r = 0; r < a.size(); ++r)
    for (size_t k = 0; k < a[r].size(); ++k)
      d = std::max(d, (a[r].X[k] + shift - b[r].X[k]).norm());
  return d;
}

// How far the rod moved from its straight start: the differences above must be small
// relative to this for the comparisons to mean anything.
double Displacement(const std::vector<RodNodes> &a) {
  double d = 0;
  const Vector3d base = a[0].X[0];
  for (size_t k = 0; k < a[0].size(); ++k) {
    const Vector3d lateral = a[0].X[k] - base;
    d = std::max(d, std::hypot(lateral.x(), lateral.y()));
  }
  return d;
}

struct CouplingFixture : ::testing::Test {
  Grid grid;
  RodSet rods;
  std::unique_ptr<FluidModel> fluid;
  IBCoupling coupling;
  std::vector<RodNodes> nodes;
  void Build(const char *reaction) {
    PETSC_OK(PetscOptionsClear(nullptr));
    PETSC_OK(PetscOptionsInsertString(nullptr,
                                      (std::string("-rod_length 1.5 -rod0_motor_position 1,1,0.5 "
                                                   "-ib_motor_reaction ") +
                                       reaction)
                                          .c_str()));
    ASSERT_EQ(GridCreate(PETSC_COMM_WORLD, {16, 16, 16}, {2.0, 2.0, 2.0}, grid), 0);
    FluidParams fp;
    fp.solver = FLUID_SOLVER_FFT;
    ASSERT_EQ(StokesModelCreate(grid, fp, fluid), 0);
    ASSERT_EQ(RodSetFromOptions(PETSC_COMM_WORLD, 1, grid.h, rods), 0);
    CouplingParams cp;
    ASSERT_EQ(CouplingParamsFromOptions(PETSC_COMM_WORLD, cp), 0);
    ASSERT_EQ(coupling.Setup(grid, rods, cp, fluid.get()), 0);
    coupling.RegisterLoadLaw(std::make_unique<ElasticLoadLaw>());
    PETSC_OK(PetscOptionsClear(nullptr));
    // A bent, twisted configuration: a perturbed helix with perturbed triads.
    RodNodes rod;
    const PetscInt M = rods.rods[0].M;
    for (PetscInt k = 0; k < M; ++k) {
      const double s = k * rods.rods[0].ds;
      rod.X.emplace_back(1 + 0.2 * std::sin(3 * s), 1 + 0.2 * std::cos(2 * s), 0.5 + 0.9 * s);
      rod.q.push_back(
          Eigen::Quaterniond(Eigen::AngleAxisd(0.7 * s, Vector3d(0.3, 0.2, 1).normalized())));
    }
    nodes = {rod};
  }
  void TearDown() override {
    PETSC_OK(coupling.Destroy());
    if (fluid) {
      PETSC_OK(fluid->Destroy());
    }
    PETSC_OK(GridDestroy(grid));
  }
  Vector3d GridForce(Vec fb) {
    PetscScalar sum[3];
    PETSC_EXPECT_OK(VecStrideSumAll(fb, sum));
    return Vector3d(sum[0], sum[1], sum[2]) * grid.cell_volume();
  }
};

TEST_F(CouplingFixture, SpreadMotorGivesForceFreeFluid) {
  Build("spread");
  std::vector<RodVelocities> vel;
  ASSERT_EQ(coupling.Evaluate(0, 0, nodes, vel), 0);
  // The rod's loads balance, and so does the spread field (the mean removal is then a no-op).
  Vector3d f_sum = Vector3d::Zero(), torque = Vector3d::Zero();
  double scale = 0;
  const auto &loads = coupling.Loads()[0];
  for (size_t k = 0; k < nodes[0].size(); ++k) {
    f_sum += loads.f[k];
    torque += nodes[0].X[k].cross(loads.f[k]) + loads.n[k];
    scale += loads.f[k].norm();
  }
  EXPECT_GT(scale, 1e-3);
  EXPECT_LT(f_sum.norm(), 1e-13 * scale);
  EXPECT_LT(torque.norm(), 1e-12 * scale);
  IBTransfer transfer;
  Vec fb;
  PETSC_OK(DMCreateGlobalVector(grid.vec, &fb));
  PETSC_OK(transfer.Setup(grid, 1));
  PETSC_OK(transfer.Spread(nodes[0].X, loads.f, loads.n, fb));
  EXPECT_LT(GridForce(fb).norm(), 1e-13 * scale);
  PETSC_OK(VecDestroy(&fb));
  PETSC_OK(transfer.Destroy());
}

TEST_F(CouplingFixture, AbsorbedMotorThrustIsRemovedAsMean) {
  Build("absorb");
  std::vector<RodVelocities> vel;
  ASSERT_EQ(coupling.Evaluate(0, 0, nodes, vel), 0);
  const auto &loads = coupling.Loads()[0];
  // Without the motor node the rod pushes the net force -f_0 into the box ...
  std::vector<Vector3d> X(nodes[0].X.begin() + 1, nodes[0].X.end());
  std::vector<Vector3d> f(loads.f.begin() + 1, loads.f.end()),
      n(loads.n.begin() + 1, loads.n.end());
  IBTransfer transfer;
  Vec fb;
  PETSC_OK(DMCreateGlobalVector(grid.vec, &fb));
  PETSC_OK(transfer.Setup(grid, 1));
  PETSC_OK(transfer.Spread(X, f, n, fb));
  const Vector3d thrust = GridForce(fb);
  EXPECT_LT((thrust + loads.f[0]).norm(), 1e-12 * loads.f[0].norm());
  EXPECT_GT(thrust.norm(), 1e-4);
  // ... which the coupling removes as a uniform mean: the fluid gets no net force.
  EXPECT_LT(GridForce(coupling.BodyForce()).norm(), 1e-13 * thrust.norm());
  PETSC_OK(VecDestroy(&fb));
  PETSC_OK(transfer.Destroy());
  // The motor node does not move, and its triad turns at the motor rate.
  EXPECT_EQ(vel[0].V[0].norm(), 0.0);
  EXPECT_NEAR(vel[0].Omega[0].z(), 2 * M_PI * 100, 1e-9);
}

TEST(Dynamics, TranslationByWholeCellsLeavesDynamicsUnchanged) {
  const auto a = RunScene(PETSC_COMM_WORLD, kSmallScene);
  // h = 0.25: shift by (3, -2, 5) cells
  const Vector3d shift(0.75, -0.5, 1.25);
  const auto b =
      RunScene(PETSC_COMM_WORLD, std::string(kSmallScene) + " -rod0_motor_position 2.75,1.5,2.25");
  EXPECT_GT(Displacement(a), 1e-3);
  EXPECT_LT(MaxPositionDifference(a, b, shift), 1e-10 * Displacement(a));
}

// Largest distance of rod b from the image of rod a in the plane x = 2, in position and in
// triad: (D1, D2, D3) -> (-M D1, M D2, M D3).
std::pair<double, double> MirrorDefect(const RodNodes &a, const RodNodes &b) {
  const Eigen::Matrix3d M = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  const Vector3d x0(2, 0, 0);
  double dx = 0, dD = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    dx = std::max(dx, (M * (a.X[k] - x0) + x0 - b.X[k]).norm());
    const Eigen::Matrix3d Da = TriadFromQuaternion(a.q[k]), Db = TriadFromQuaternion(b.q[k]);
    dD = std::max(dD, (-M * Da.col(0) - Db.col(0)).norm());
    dD = std::max(dD, (M * Da.col(1) - Db.col(1)).norm());
    dD = std::max(dD, (M * Da.col(2) - Db.col(2)).norm());
  }
  return {dx, dD};
}

TEST(Dynamics, MirrorImageGivesMirroredTrajectory) {
  // Left-handed turning CCW against its image in the plane x = 2 (a face plane): a
  // right-handed rod turning CW.
  const auto a = RunScene(PETSC_COMM_WORLD, kSmallScene);
  const auto b =
      RunScene(PETSC_COMM_WORLD,
               std::string(kSmallScene) + " -rod_handedness right -rod0_motor_frequency -100");
  const auto [dx, dD] = MirrorDefect(a[0], b[0]);
  EXPECT_GT(Displacement(a), 1e-3);
  EXPECT_LT(dx, 1e-10 * Displacement(a));
  EXPECT_LT(dD, 1e-9);
}

TEST(Dynamics, MirrorSymmetricPairInContactStaysMirrorSymmetric) {
  // A left-handed rod turning CCW and its image in the plane x = 2, pushing each other
  // through the repulsion from the start: rod 1 must stay the image of rod 0.
  const std::string pair =
      "-grid_n 16 -domain_length 4 -rods 2 -rod_length 1.5 -rod0_handedness left "
      "-rod1_handedness right -rod0_motor_position 1.625,2,1 -rod1_motor_position 2.375,2,1 "
      "-rod0_motor_frequency 100 -rod1_motor_frequency -100 -ib_repulsion_stiffness 0.2 "
      "-fluid_solver fft -output_interval 1e-4 -allow_initial_contact ";
  const std::string euler = pair + "-ts_type euler -ts_dt 5e-7 -ts_max_time 4e-4";
  const auto a = RunScene(PETSC_COMM_WORLD, euler + " -ib_repulsion_distance 0.8");
  const auto apart = RunScene(PETSC_COMM_WORLD, euler + " -ib_repulsion_distance 0.01");
  const double pushed = MaxPositionDifference(a, apart); // what the repulsion moved
  EXPECT_GT(pushed, 1e-2);
  const auto [dx, dD] = MirrorDefect(a[0], a[1]);
  EXPECT_LT(dx, 1e-10 * pushed);
  EXPECT_LT(dD, 1e-9);
  // The split scheme with the repulsion blocks between rods in its Jacobian: the Jacobian's
  // finite differences use increments scaled by each unknown, which the mirror does not map
  // onto each other, so the image holds to the differencing error only.
  const std::string split = pair + "-ts_type rosw -ts_rosw_type 2m -ts_dt 2e-5 -ts_max_time 2e-3";
  const auto b = RunScene(PETSC_COMM_WORLD, split + " -ib_repulsion_distance 0.8");
  const auto [dx_split, dD_split] = MirrorDefect(b[0], b[1]);
  EXPECT_LT(dx_split, 1e-5 * pushed);
  EXPECT_LT(dD_split, 1e-5);
}

TEST(Dynamics, KrylovMatchesFftTrajectory) {
  const auto a = RunScene(PETSC_COMM_WORLD, kSmallScene);
  const auto b = RunScene(PETSC_COMM_WORLD, std::string(kSmallScene) +
                                                " -fluid_solver krylov -pressure_ksp_rtol 1e-10 "
                                                "-velocity_ksp_rtol 1e-10");
  EXPECT_GT(Displacement(a), 1e-3);
  EXPECT_LT(MaxPositionDifference(a, b), 1e-6 * Displacement(a));
}

TEST(Dynamics, RankCountDoesNotChangeTrajectory) {
  // Under mpiexec -n 2 (ctest coupling_np2) the world run is distributed and the self run is
  // serial; on one rank they would be the same run, so the test could not fail there.
  PetscMPIInt size;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  ASSERT_GE(size, 2) << "needs at least two ranks (mpiexec -n 2)";
  const auto world = RunScene(PETSC_COMM_WORLD, kSmallScene);
  const auto self = RunScene(PETSC_COMM_SELF, kSmallScene);
  EXPECT_LT(MaxPositionDifference(world, self), 1e-11 * Displacement(world));
}

} // namespace

namespace {

// Signed speed of the helical wave over the distal half of a single flagellum, averaged over
// the last `samples` outputs of a run of a 3 um left-handed rod turning at `frequency` Hz.
double DistalWaveSpeed(double frequency) {
  std::string dir = TempDir();
  PETSC_EXPECT_OK(PetscOptionsClear(nullptr));
  const std::string options =
      "-grid_n 16 -domain_length 5 -rods 1 -rod_length 3 -rod0_motor_position 2.5,2.5,1 "
      "-fluid_solver fft -ts_type euler -ts_dt 2e-6 -ts_max_time 8e-3 -output_interval 1e-3 "
      "-rod0_motor_frequency " +
      std::to_string(frequency) + " -output_dir " + dir;
  PETSC_EXPECT_OK(PetscOptionsInsertString(nullptr, options.c_str()));
  Simulation sim;
  EXPECT_EQ(sim.Setup(PETSC_COMM_SELF), 0);
  // Sample the wave at a few times after the rod has coiled (t > 4 ms).
  double sum = 0;
  int samples = 0;
  for (double t_end : {5e-3, 6e-3, 7e-3, 8e-3}) {
    PETSC_EXPECT_OK(TSSetMaxTime(sim.Stepper(), t_end));
    EXPECT_EQ(sim.Run(), 0);
    EXPECT_FALSE(sim.Stopped()) << sim.StopReason();
    std::vector<RodNodes> nodes;
    PETSC_EXPECT_OK(RodStateGetNodes(sim.Rods(), sim.State(), nodes));
    const auto &V = sim.Coupling().Velocities()[0].V;
    const size_t M = nodes[0].size();
    const HelicalWave w = MeasureHelicalWave(nodes[0].X, V, M / 2, M - 1);
    EXPECT_EQ(w.handedness, -1);
    sum += w.speed;
    ++samples;
  }
  PETSC_EXPECT_OK(sim.Destroy());
  PETSC_EXPECT_OK(PetscOptionsClear(nullptr));
  std::filesystem::remove_all(dir);
  return sum / samples;
}

TEST(Regression, WaveTravelsAwayFromMotorForLeftHandedCcwTowardForCw) {
  const double ccw = DistalWaveSpeed(100), cw = DistalWaveSpeed(-100);
  // A rigidly rotating helix with 2.5 um of arc per turn at 100 Hz has |c| = 250 um/s.
  EXPECT_GT(ccw, 50) << "left-handed CCW: the wave must travel away from the motor";
  EXPECT_LT(cw, -50) << "left-handed CW: the wave must travel toward the motor";
  std::printf("wave speed: CCW %.1f um/s, CW %.1f um/s\n", ccw, cw);
}

} // namespace

namespace {

TEST(Dynamics, RungeKuttaAndAdaptiveStepsAgreeWithEuler) {
  // Euler at dt has an O(dt) error; RK4 at 4 dt and adaptive RK agree with a fine Euler run.
  const std::string scene(kSmallScene);
  const auto fine = RunScene(PETSC_COMM_WORLD, scene + " -ts_dt 1e-7");
  const auto euler = RunScene(PETSC_COMM_WORLD, scene);
  const auto rk = RunScene(PETSC_COMM_WORLD, scene + " -ts_type rk -ts_rk_type 4 -ts_dt 1e-7");
  const auto adaptive = RunScene(PETSC_COMM_WORLD, scene + " -ts_type rk -ts_rk_type 3bs "
                                                           "-ts_adapt_type basic -ts_rtol 1e-6 "
                                                           "-ts_atol 1e-9");
  const double euler_error = MaxPositionDifference(euler, fine);
  EXPECT_GT(euler_error, 0);
  EXPECT_LT(MaxPositionDifference(rk, fine), euler_error);
  EXPECT_LT(MaxPositionDifference(adaptive, fine), euler_error);
}

TEST(Dynamics, UnstableStepStopsWithMessage) {
  const std::string dir = SharedTempDir(PETSC_COMM_WORLD);
  PETSC_OK(PetscOptionsClear(nullptr));
  PETSC_OK(PetscOptionsInsertString(
      nullptr, (std::string(kSmallScene) + " -ts_dt 1e-5 -output_dir " + dir).c_str()));
  Simulation sim;
  ASSERT_EQ(sim.Setup(PETSC_COMM_WORLD), 0);
  ASSERT_EQ(sim.Run(), 0);
  EXPECT_TRUE(sim.Stopped());
  EXPECT_NE(sim.StopReason().find("unstable at step"), std::string::npos) << sim.StopReason();
  EXPECT_NE(sim.StopReason().find("strain"), std::string::npos) << sim.StopReason();
  PETSC_OK(sim.Destroy());
  PETSC_OK(PetscOptionsClear(nullptr));
  RemoveSharedTempDir(PETSC_COMM_WORLD, dir);
}

TEST(Dynamics, UnusedOptionIsAnError) {
  const std::string dir = SharedTempDir(PETSC_COMM_WORLD);
  PETSC_OK(PetscOptionsClear(nullptr));
  PETSC_OK(PetscOptionsInsertString(
      nullptr, (std::string(kSmallScene) + " -rod1_length 2 -output_dir " + dir).c_str()));
  Simulation sim;
  PETSC_OK(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  const PetscErrorCode ierr = sim.Setup(PETSC_COMM_WORLD);
  PETSC_OK(PetscPopErrorHandler());
  EXPECT_EQ(ierr, PETSC_ERR_ARG_WRONG); // Simulation::CheckUnusedOptions
  PETSC_OK(sim.Destroy());
  PETSC_OK(PetscOptionsClear(nullptr));
  RemoveSharedTempDir(PETSC_COMM_WORLD, dir);
}

} // namespace

namespace {

TEST(Dynamics, NavierStokesApproachesStokesAtLowReynoldsNumber) {
  // Re ~ 1e-4 and Womersley ~ 0.06 in the paper's scene: the paper's Navier-Stokes scheme
  // and the Stokes limit give nearly the same motion; a fluid 1e4 times denser does not.
  const std::string scene(kSmallScene);
  const auto stokes = RunScene(PETSC_COMM_WORLD, scene);
  const auto ns = RunScene(PETSC_COMM_WORLD, scene + " -fluid_model navier_stokes");
  const auto dense =
      RunScene(PETSC_COMM_WORLD, scene + " -fluid_model navier_stokes -fluid_rho 1e-8");
  const double scale = Displacement(stokes);
  EXPECT_LT(MaxPositionDifference(stokes, ns), 1e-2 * scale);
  EXPECT_GT(MaxPositionDifference(stokes, dense), 10 * MaxPositionDifference(stokes, ns));
}

} // namespace
