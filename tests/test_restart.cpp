// Checkpoint and restart: a run of 2n steps and a run of n steps restarted for n more give
// identical states and identical diagnostics rows, for the Stokes and Navier-Stokes models.
#include "run/simulation.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace flagella;

namespace {

// A PETSc or flagella call that must succeed: ASSERT where the function may return early,
// EXPECT in functions that return a value.
#define PETSC_OK(call) ASSERT_EQ((call), 0)
#define PETSC_EXPECT_OK(call) EXPECT_EQ((call), 0)

const std::string kScene =
    "-grid_n 16 -domain_length 4 -rods 2 -rod_length 1.5 "
    "-rod0_motor_position 1.5,2,1 -rod1_motor_position 2.5,2,1 "
    "-rod1_motor_frequency 102 -fluid_solver fft -ts_type euler "
    "-ts_dt 5e-7 -ts_exact_final_time stepover -output_interval 2e-5 "
    "-markers -markers_planes 1.5,2.5 -markers_per_side 4 -markers_times 4e-5";

// Removes a directory on rank 0 once every rank is done with it.
void RemoveDir(const std::string &dir) {
  PetscMPIInt rank;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Barrier(PETSC_COMM_WORLD);
  if (rank == 0) std::filesystem::remove_all(dir);
  MPI_Barrier(PETSC_COMM_WORLD);
}

// A new directory from mkdtemp(prefix + "XXXXXX") on rank 0, the same on every rank: tests that
// ctest runs at once (restart, restart_np2) never share one.
std::string SharedTempDir(const std::string &prefix) {
  PetscMPIInt rank;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  std::string dir = (std::filesystem::temp_directory_path() / (prefix + "XXXXXX")).string();
  int made = 1;
  if (rank == 0) made = mkdtemp(dir.data()) != nullptr;
  MPI_Bcast(&made, 1, MPI_INT, 0, PETSC_COMM_WORLD);
  MPI_Bcast(dir.data(), (int)dir.size(), MPI_CHAR, 0, PETSC_COMM_WORLD);
  EXPECT_TRUE(made) << dir;
  return dir;
}

std::string Slurp(const std::string &path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs to `steps` steps in `dir`; returns the final state.
std::vector<PetscScalar> RunSteps(const std::string &options, const std::string &dir, int steps) {
  PETSC_EXPECT_OK(PetscOptionsClear(nullptr));
  PETSC_EXPECT_OK(PetscOptionsInsertString(
      nullptr,
      (options + " -output_dir " + dir + " -ts_max_steps " + std::to_string(steps)).c_str()));
  Simulation sim;
  std::vector<PetscScalar> y;
  EXPECT_EQ(sim.Setup(PETSC_COMM_WORLD), 0);
  EXPECT_EQ(sim.Run(), 0);
  EXPECT_FALSE(sim.Stopped()) << sim.StopReason();
  const PetscScalar *a;
  PetscInt n;
  PETSC_EXPECT_OK(VecGetLocalSize(sim.State(), &n));
  PETSC_EXPECT_OK(VecGetArrayRead(sim.State(), &a));
  y.assign(a, a + n);
  PETSC_EXPECT_OK(VecRestoreArrayRead(sim.State(), &a));
  PETSC_EXPECT_OK(sim.Destroy());
  PETSC_EXPECT_OK(PetscOptionsClear(nullptr));
  return y;
}

class Restart : public ::testing::TestWithParam<const char *> {};

TEST_P(Restart, ContinuesExactly) {
  const std::string scene = kScene + " " + GetParam();
  const std::string whole = SharedTempDir("flagella_restart_whole_"),
                    split = SharedTempDir("flagella_restart_split_");
  const int n = 120;
  // 120 steps of 5e-7 s = 6e-5 s: checkpoints every 3e-5 s fall on steps 60 and 120.
  const auto a = RunSteps(scene + " -checkpoint_interval 3e-5", whole, 2 * n);
  RunSteps(scene + " -checkpoint_interval 3e-5", split, n);
  ASSERT_TRUE(std::filesystem::exists(split + "/checkpoint_120.h5"));
  EXPECT_FALSE(std::filesystem::exists(split + "/checkpoint_120.h5.tmp"));
  const auto b = RunSteps(
      scene + " -checkpoint_interval 3e-5 -restart " + split + "/checkpoint_120.h5", split, 2 * n);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "state entry " << i;
  EXPECT_EQ(Slurp(whole + "/rods.csv"), Slurp(split + "/rods.csv"));
  EXPECT_EQ(Slurp(whole + "/pairs.csv"), Slurp(split + "/pairs.csv"));
  EXPECT_EQ(Slurp(whole + "/rods.pvd"), Slurp(split + "/rods.pvd"));
  EXPECT_EQ(Slurp(whole + "/markers.pvd"), Slurp(split + "/markers.pvd"));
  EXPECT_EQ(Slurp(whole + "/markers_240.vtp"), Slurp(split + "/markers_240.vtp"));
  EXPECT_GT(Slurp(whole + "/pairs.csv").size(), 100u);
  RemoveDir(whole), RemoveDir(split);
}

// The third: the split scheme with the rods in contact from the start (motors 0.078 um apart,
// D = 0.08 um), so that the near field and the pairs about to close are in its Jacobian; the
// fourth: the multirate step in the same contact, its Jacobian lagged over substeps; the fifth:
// the contact as a constraint, between two straight rods crossing 0.09 um apart and pressed
// together by their bending (D = 0.1 um), so that the checkpoint holds a pair's carried force.
#define IN_CONTACT                                                                                 \
  " -rod1_motor_position 1.578,2,1 -ib_repulsion_distance 0.08 -allow_initial_contact"
#define PRESSED                                                                                    \
  " -rod_kappa1 0 -rod_tau 0 -rod1_motor_position 2.1,2.09,1 -rod0_motor_axis 0.3,0,1 "            \
  "-rod1_motor_axis -0.3,0,1 -ib_repulsion_distance 0.1 -ib_repulsion_stiffness 2 "                \
  "-allow_initial_contact -ib_contact_treatment constraint"
INSTANTIATE_TEST_SUITE_P(Models, Restart,
                         ::testing::Values("-fluid_model stokes", "-fluid_model navier_stokes",
                                           "-fluid_model stokes -ts_type rosw -ts_rosw_type 2m "
                                           "-ts_adapt_type none" IN_CONTACT,
                                           "-fluid_model stokes -ts_type mri -ts_mri_substeps 4 "
                                           "-ts_mri_jacobian_lag 2" IN_CONTACT,
                                           "-fluid_model stokes -ts_type rosw -ts_rosw_type 2m "
                                           "-ts_adapt_type none" PRESSED));
#undef IN_CONTACT

// A run that stops as unstable writes the state before the failed step, with the contacts'
// carried forces that went with it: restarted from there it continues as a run that never
// stopped does from its checkpoint of the same step. Pressed rods as in the fifth instance
// above; -max_strain 1.3e-3 stops the run in its second step.
TEST(RestartAfterStop, TheStoppedRunsCheckpointContinuesLikeTheUninterruptedRun) {
  const std::string scene =
      kScene + " -fluid_model stokes -ts_type rosw -ts_rosw_type 2m -ts_adapt_type none" PRESSED;
  const std::string whole = SharedTempDir("flagella_restart_good_"),
                    stopped = SharedTempDir("flagella_restart_stopped_");
  RunSteps(scene + " -checkpoint_interval 5e-7", whole, 1);
  PETSC_OK(PetscOptionsClear(nullptr));
  PETSC_OK(PetscOptionsInsertString(
      nullptr,
      (scene + " -max_strain 1.3e-3 -output_dir " + stopped + " -ts_max_steps 40").c_str()));
  {
    Simulation sim;
    ASSERT_EQ(sim.Setup(PETSC_COMM_WORLD), 0);
    ASSERT_EQ(sim.Run(), 0);
    EXPECT_TRUE(sim.Stopped());
    PETSC_OK(sim.Destroy());
  }
  ASSERT_TRUE(std::filesystem::exists(stopped + "/checkpoint_1.h5"));
  const auto a = RunSteps(scene + " -restart " + whole + "/checkpoint_1.h5", whole, 40);
  const auto b = RunSteps(scene + " -restart " + stopped + "/checkpoint_1.h5", stopped, 40);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "state entry " << i;
  RemoveDir(whole), RemoveDir(stopped);
}
#undef PRESSED

TEST(RestartErrors, MismatchedRodsOrGridAreRejected) {
  const std::string dir = SharedTempDir("flagella_restart_bad_");
  RunSteps(kScene + " -checkpoint_interval 1e-5", dir, 20);
  const std::string file = dir + "/checkpoint_20.h5";
  ASSERT_TRUE(std::filesystem::exists(file));
  for (const char *bad : {"-grid_n 32", "-rod_length 2", "-rods 1"}) {
    PETSC_OK(PetscOptionsClear(nullptr));
    PETSC_OK(PetscOptionsInsertString(nullptr, (kScene + " " + bad + " -restart " + file +
                                                " -output_dir " + dir + " -allow_unused_options")
                                                   .c_str()));
    Simulation sim;
    PETSC_OK(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
    // Simulation::ReadCheckpoint: rod count, node count or grid differ from the checkpoint's.
    EXPECT_EQ(sim.Setup(PETSC_COMM_WORLD), PETSC_ERR_ARG_INCOMP) << bad;
    PETSC_OK(PetscPopErrorHandler());
    PETSC_OK(sim.Destroy());
  }
  PETSC_OK(PetscOptionsClear(nullptr));
  RemoveDir(dir);
}

} // namespace
