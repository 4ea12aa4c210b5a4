// Time steps beyond the explicit limit: the stability limit of the paper's explicit Euler
// scheme, the split scheme (local part implicit, the rest explicit) far past it, and the
// convergence orders in dt of the split Rosenbrock and of backward Euler.
#include "run/simulation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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

// The paper's rod and fluid (Table I defaults) on a coarse 16^3 grid, h = 0.625 um. The
// explicit Euler limit of this scene over 5 ms is in [1.00e-5, 1.07e-5) s
// (postprocess/stability_limit.py --time 5e-3 -- <this scene> -ts_type euler).
const std::string kScene = "-grid_n 16 -domain_length 10 -rods 1 -rod_length 6 "
                           "-rod0_motor_position 5,5,2 -rod0_motor_frequency 100 "
                           "-fluid_solver fft -output_interval 1e-3 ";
const double kEulerLimit = 1.0e-5;

struct Outcome {
  bool stopped = false;
  std::string reason;
  std::vector<RodNodes> nodes;
  PetscInt steps = 0;
};

Outcome RunScene(const std::string &options) {
  char tmpl[] = "/tmp/flagella_implicit_XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  PETSC_EXPECT_OK(PetscOptionsClear(nullptr));
  PETSC_EXPECT_OK(
      PetscOptionsInsertString(nullptr, (kScene + options + " -output_dir " + dir).c_str()));
  Simulation sim;
  Outcome out;
  EXPECT_EQ(sim.Setup(PETSC_COMM_SELF), 0);
  EXPECT_EQ(sim.Run(), 0);
  out.stopped = sim.Stopped();
  out.reason = sim.StopReason();
  PETSC_EXPECT_OK(RodStateGetNodes(sim.Rods(), sim.State(), out.nodes));
  PETSC_EXPECT_OK(TSGetStepNumber(sim.Stepper(), &out.steps));
  PETSC_EXPECT_OK(sim.Destroy());
  PETSC_EXPECT_OK(PetscOptionsClear(nullptr));
  std::filesystem::remove_all(dir);
  return out;
}

double MaxPositionDifference(const std::vector<RodNodes> &a, const std::vector<RodNodes> &b) {
  double d = 0;
  for (size_t k = 0; k < a[0].size(); ++k) d = std::max(d, (a[0].X[k] - b[0].X[k]).norm());
  return d;
}

std::string Fixed(const std::string &type, double dt, double t_end) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), "-ts_type %s -ts_adapt_type none -ts_dt %.10g -ts_max_time %.10g",
                type.c_str(), dt, t_end);
  return buf;
}

TEST(StabilityLimit, ExplicitEulerIsStableBelowItsLimitAndStopsAboveIt) {
  const Outcome below = RunScene(Fixed("euler", 0.8 * kEulerLimit, 5e-3));
  EXPECT_FALSE(below.stopped) << below.reason;
  const Outcome above = RunScene(Fixed("euler", 1.3 * kEulerLimit, 5e-3));
  EXPECT_TRUE(above.stopped);
  EXPECT_NE(above.reason.find("unstable at step"), std::string::npos) << above.reason;
}

TEST(StabilityLimit, SplitRosenbrockIsStableAtTenTimesTheEulerLimit) {
  const Outcome split = RunScene(Fixed("rosw -ts_rosw_type 2m", 10 * kEulerLimit, 2e-2));
  EXPECT_FALSE(split.stopped) << split.reason;
  // The same step without the local part implicit is explicit RK2 and blows up.
  const Outcome rk = RunScene(Fixed("rk -ts_rk_type 2a", 10 * kEulerLimit, 2e-2));
  EXPECT_TRUE(rk.stopped);
}

TEST(StabilityLimit, FailedNewtonSolveStopsWithMessage) {
  // Newton with only the local part's Jacobian does not converge at 10x the Euler limit: the
  // run stops, naming the failure, instead of aborting.
  const Outcome be = RunScene(Fixed("beuler", 10 * kEulerLimit, 1e-3));
  EXPECT_TRUE(be.stopped);
  EXPECT_NE(be.reason.find("DIVERGED_NONLINEAR_SOLVE"), std::string::npos) << be.reason;
  // Jacobian-free Newton-Krylov with that Jacobian as preconditioner does.
  const Outcome jfnk = RunScene(Fixed("beuler", 10 * kEulerLimit, 1e-3) + " -snes_mf_operator");
  EXPECT_FALSE(jfnk.stopped) << jfnk.reason;
}

TEST(SplitJacobian, KrylovPathMatchesFftPath) {
  // The local mobility is measured by solves of unrelated loads (a warm start from the last
  // one once made the Krylov solve diverge), then the split steps as on the FFT path.
  const std::string split = Fixed("rosw -ts_rosw_type 2m", 5e-5, 1e-3);
  const Outcome fft = RunScene(split);
  const Outcome krylov = RunScene(split + " -fluid_solver krylov -pressure_ksp_rtol 1e-11 "
                                          "-velocity_ksp_rtol 1e-11");
  ASSERT_FALSE(fft.stopped) << fft.reason;
  ASSERT_FALSE(krylov.stopped) << krylov.reason;
  EXPECT_LT(MaxPositionDifference(fft.nodes, krylov.nodes), 1e-7);
}

TEST(SplitJacobian, FixedMultigridCyclesPerSolveStayCloseToTheFftPath) {
  // options/krylov_cycles.opts: Richardson with k multigrid cycles per Poisson solve, each
  // solve warm-started from the last. The iteration error stays a fraction of the change
  // between consecutive solves instead of growing over the 100 steps, and shrinks with k.
  const std::string split = Fixed("rosw -ts_rosw_type 2m", 5e-5, 5e-3);
  const auto cycles = [](int k) {
    std::string opts = " -fluid_solver krylov";
    for (const char *p : {"pressure", "velocity"})
      opts += std::string(" -") + p + "_ksp_type richardson -" + p + "_ksp_max_it " +
              std::to_string(k) + " -" + p + "_ksp_norm_type none -" + p +
              "_ksp_convergence_test skip";
    return opts;
  };
  const Outcome fft = RunScene(split);
  const Outcome one = RunScene(split + cycles(1)), two = RunScene(split + cycles(2));
  ASSERT_FALSE(fft.stopped) << fft.reason;
  ASSERT_FALSE(one.stopped) << one.reason;
  ASSERT_FALSE(two.stopped) << two.reason;
  const double moved = MaxPositionDifference(fft.nodes, RunScene(Fixed("euler", 1e-6, 1e-6)).nodes);
  const double error1 = MaxPositionDifference(fft.nodes, one.nodes);
  const double error2 = MaxPositionDifference(fft.nodes, two.nodes);
  std::printf("max node distance to the FFT path: %.3g um (1 cycle), %.3g um (2 cycles); nodes "
              "moved %.3g um\n",
              error1, error2, moved);
  EXPECT_LT(error1, 5e-3 * moved);
  EXPECT_LT(error2, 0.5 * error1);
}

// -ib_contact_mobility `mobility`: near_field or near_field_all.
void CheckSplitJacobianInContact(const std::string &mobility) {
  // Two straight rods 0.036 um apart, rod 1 shifted along them by 0.3 um (ds = 0.316 um) so
  // that its node k lies beside rod 0's node k + 1, 0.039 um away (repulsion range 0.04 um):
  // the nodes are in contact in pairs of different colours of the coloring. The Jacobian of
  // F = Ydot - L(Y) applied to a perturbation of rod 1 only must match centred differences of
  // F also in the rows of rod 0, which see rod 1 through the analytic blocks between rods
  // alone; applied to a perturbation of both rods it must match too (the rods share the
  // coloring's colours, which is exact only while what it differentiates does not couple them:
  // with the repulsion in it, the error is 8e6 against 0.3).
  char tmpl[] = "/tmp/flagella_implicit_XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  PETSC_OK(PetscOptionsClear(nullptr));
  PETSC_OK(PetscOptionsInsertString(
      nullptr, (kScene +
                " -rods 2 -rod0_motor_position 5,5,2 -rod1_motor_position 5.03,5.02,2.3 "
                "-allow_initial_contact -ts_type rosw -ts_dt 1e-5 -ts_max_time 1e-5 "
                "-ib_contact_mobility " +
                mobility + " -output_dir " + dir)
                   .c_str()));
  Simulation sim;
  ASSERT_EQ(sim.Setup(PETSC_COMM_SELF), 0);
  TS ts = sim.Stepper();
  ASSERT_EQ(TSSetSolution(ts, sim.State()), 0);
  ASSERT_EQ(TSSetUp(ts), 0);
  const PetscInt rod1 = kRodNodeDof * sim.Rods().offset[1], n = kRodNodeDof * sim.Rods().NumNodes();
  Vec Y = sim.State(), Ydot, V, Yp, Ym, Fp, Fm, JV;
  PETSC_OK(VecDuplicate(Y, &Ydot));
  PETSC_OK(VecDuplicate(Y, &V));
  PETSC_OK(VecDuplicate(Y, &Yp));
  PETSC_OK(VecDuplicate(Y, &Ym));
  PETSC_OK(VecDuplicate(Y, &Fp));
  PETSC_OK(VecDuplicate(Y, &Fm));
  PETSC_OK(VecDuplicate(Y, &JV));
  PETSC_OK(VecZeroEntries(Ydot));
  if (mobility.rfind("near_field_all", 0) == 0) {
    // Sheared triads, so that the rods' own loads, and the near field's dependence on where
    // they act, are not zero.
    PetscScalar *y;
    PETSC_OK(VecGetArray(Y, &y));
    for (PetscInt i = 0; i < n; i += kRodNodeDof) y[i + 4] += 0.02 * std::sin(0.7 * i);
    PETSC_OK(VecRestoreArray(Y, &y));
  }
  const double eps = 1e-7, shift = 1e5, t = 0;
  Mat A, B;
  ASSERT_EQ(TSGetIJacobian(ts, &A, &B, nullptr, nullptr), 0);
  // Twice, first at another shift: the second replaces the first's rows (NodeRows).
  ASSERT_EQ(TSComputeIJacobian(ts, t, Y, Ydot, 3 * shift, A, B, PETSC_TRUE), 0);
  ASSERT_EQ(TSComputeIJacobian(ts, t, Y, Ydot, shift, A, B, PETSC_TRUE), 0);
  for (const bool both : {false, true}) {
    // A smooth perturbation of rod 1's positions (node k moves by (sin, cos, 0) of 0.3 k), and
    // with both of rod 0's by (cos, 0, sin) of 0.5 k.
    PetscScalar *v;
    PETSC_OK(VecZeroEntries(V));
    PETSC_OK(VecGetArray(V, &v));
    for (PetscInt i = rod1; i < n; i += kRodNodeDof) {
      const double k = (i - rod1) / kRodNodeDof;
      v[i] = std::sin(0.3 * k), v[i + 1] = std::cos(0.3 * k);
    }
    for (PetscInt i = 0; both && i < rod1; i += kRodNodeDof) {
      const double k = i / kRodNodeDof;
      v[i] = std::cos(0.5 * k), v[i + 2] = std::sin(0.5 * k);
      v[i + 4] = 0.1 * std::sin(0.2 * k); // and its triads
    }
    PETSC_OK(VecRestoreArray(V, &v));
    PETSC_OK(VecWAXPY(Yp, eps, V, Y));
    PETSC_OK(VecWAXPY(Ym, -eps, V, Y));
    ASSERT_EQ(TSComputeIFunction(ts, t, Yp, Ydot, Fp, PETSC_TRUE), 0);
    ASSERT_EQ(TSComputeIFunction(ts, t, Ym, Ydot, Fm, PETSC_TRUE), 0);
    PETSC_OK(VecAXPY(Fp, -1, Fm));
    PETSC_OK(VecScale(Fp, 1 / (2 * eps))); // dF/dY V
    PETSC_OK(MatMult(B, V, JV));
    PETSC_OK(VecAXPY(JV, -shift, V)); // (shift I - dL/dY) V - shift V = dF/dY V
    const PetscScalar *fd, *jv;
    PETSC_OK(VecGetArrayRead(Fp, &fd));
    PETSC_OK(VecGetArrayRead(JV, &jv));
    double rod0_fd = 0, rod0_err = 0, all_fd = 0, all_err = 0, q_fd = 0, q_err = 0;
    for (PetscInt i = 0; i < n; ++i) {
      const double e = std::abs(fd[i] - jv[i]), m = std::abs(fd[i]);
      all_fd = std::max(all_fd, m), all_err = std::max(all_err, e);
      if (i < rod1) rod0_fd = std::max(rod0_fd, m), rod0_err = std::max(rod0_err, e);
      if (i % kRodNodeDof >= 3) q_fd = std::max(q_fd, m), q_err = std::max(q_err, e);
    }
    PETSC_OK(VecRestoreArrayRead(Fp, &fd));
    PETSC_OK(VecRestoreArrayRead(JV, &jv));
    std::printf("%s, %s: rows of rod 0: |dF/dY V| %.3e, error %.3e; all rows: %.3e, error %.3e\n",
                mobility.c_str(), both ? "both rods" : "rod 1", rod0_fd, rod0_err, all_fd, all_err);
    EXPECT_GT(rod0_fd, 1e-3 * all_fd); // rod 0 does feel rod 1
    EXPECT_LT(rod0_err, 1e-5 * rod0_fd);
    EXPECT_LT(all_err, 1e-5 * all_fd);
    std::printf("  quaternion rows: |dF/dY V| %.3e, error %.3e\n", q_fd, q_err);
    EXPECT_LT(q_err, 1e-5 * q_fd); // the triads' rows on their own scale
  }
  for (Vec *w : {&Ydot, &V, &Yp, &Ym, &Fp, &Fm, &JV}) PETSC_OK(VecDestroy(w));
  PETSC_OK(sim.Destroy());
  PETSC_OK(PetscOptionsClear(nullptr));
  std::filesystem::remove_all(dir);
}

TEST(SplitJacobian, MatchesDifferencesOfTheImplicitPartForRodsInContact) {
  CheckSplitJacobianInContact("near_field");
}

// With the near field of the rods' own loads too (-ib_contact_mobility near_field_all): rod 0's
// rows see rod 1's elastic loads through it, their Jacobian taken from the coloring's rows.
TEST(SplitJacobian, MatchesDifferencesWithTheNearFieldOfTheRodsOwnLoads) {
  CheckSplitJacobianInContact("near_field_all");
}

// And with their torques' rotational near field (-ib_contact_near_field_torques): rod 0's
// quaternion rows see rod 1's torques, d n / d Y recovered from the coloring's rows.
TEST(SplitJacobian, MatchesDifferencesWithTheNearFieldOfTheRodsOwnTorques) {
  CheckSplitJacobianInContact("near_field_all -ib_contact_near_field_torques");
}

// Two straight rods crossing at an angle, 0.28 um apart at the crossing in their rest shapes
// (motors still), pressed into each other by their bending against the paper's repulsion
// (D = 0.3125 um, c_r = 200 g/s^2).
const std::string kPressed =
    "-rods 2 -rod_kappa1 0 -rod_tau 0 -rod0_motor_position 4,5,2 -rod1_motor_position 6,5.28,2 "
    "-rod0_motor_axis 0.3,0,1 -rod1_motor_axis -0.3,0,1 -rod0_motor_frequency 0 "
    "-rod1_motor_frequency 0 -ib_repulsion_distance 0.3125 -ib_repulsion_stiffness 200 "
    "-max_strain 0.2 -ts_type rosw -ts_rosw_type 2m -ts_adapt_type none -allow_initial_contact ";

// The smallest distance between nodes of the two rods, the motor nodes left out.
double ContactDistance(const Outcome &out) {
  double d = 1e300;
  for (size_t k = 1; k < out.nodes[0].size(); ++k)
    for (size_t l = 1; l < out.nodes[1].size(); ++l)
      d = std::min(d, (out.nodes[0].X[k] - out.nodes[1].X[l]).norm());
  return d;
}

// Runs the pressed rods with `stepping` to 2, 4, ..., 12 ms; returns ContactDistance at each,
// or nothing if the run stopped itself.
std::vector<double> PressedContactDistances(const std::string &stepping) {
  std::vector<double> distances;
  for (int ms = 2; ms <= 12; ms += 2) {
    const Outcome out =
        RunScene(kPressed + stepping + " -ts_max_time " + std::to_string(ms * 1e-3));
    if (out.stopped) return {};
    const double d = ContactDistance(out);
    distances.push_back(d);
    std::printf("%s: %d ms: %.4f um\n", stepping.c_str(), ms, d);
  }
  return distances;
}

TEST(RodsInContact, PressedRodsStepStablyAtFiveTimesTheOldLimitAndDoNotPenetrate) {
  // The scheme before (-ib_contact_mobility slip -ib_repulsion_jacobian_steps 0) runs this
  // scene at 2e-5 s and stops at the first step of 4e-5 s (strain check). The default scheme
  // runs 4e-5 and 1e-4 s, and the nodes never come closer than D after the start (they
  // bounce apart from the initial 10 % overlap, as the scheme before does at 1e-5 s).
  const double D = 0.3125;
  const std::string before = "-ib_contact_mobility slip -ib_repulsion_jacobian_steps 0 ";
  EXPECT_EQ(PressedContactDistances(before + "-ts_dt 2e-5").size(), 6u);
  EXPECT_TRUE(PressedContactDistances(before + "-ts_dt 4e-5").empty());
  for (const char *dt : {"4e-5", "1e-4"}) {
    const std::vector<double> d = PressedContactDistances(std::string("-ts_dt ") + dt);
    ASSERT_EQ(d.size(), 6u) << "stopped at dt " << dt;
    EXPECT_GT(*std::min_element(d.begin(), d.end()), 0.99 * D) << "dt " << dt;
  }
}

TEST(RodsInContact, TheConstraintHoldsPressedRodsAtDAtTenTimesTheOldLimitWithASofterSpring) {
  // -ib_contact_treatment constraint: eq. 28 at c_r = 2 g/s^2 (100x softer than the scene's)
  // about the force each pair carried at the last step's end. At 1e-4 and 2e-4 s (5x and 10x
  // the step at which the scheme before stops; at 2e-4 s also with the near field of the rods'
  // own loads in the implicit part) the nodes come out of the initial overlap and
  // end within 2 % of D (at 2e-4 s, 1.0105 D at 12 ms: a pair released from its load keeps
  // its carried force for a few steps, which decays by c (d/D - 1) a step). At c_r = 0.02 the
  // spring alone leaves them within D; the constraint does not (it holds them beyond D while their
  // carried forces decay, 0.3341 um at 12 ms).
  const double D = 0.3125;
  for (const char *dt : {"1e-4", "2e-4", "2e-4 -ib_contact_mobility near_field_all"}) {
    const std::vector<double> d = PressedContactDistances(
        std::string("-ib_repulsion_stiffness 2 -ib_contact_treatment constraint -ts_dt ") + dt);
    ASSERT_EQ(d.size(), 6u) << "stopped at dt " << dt;
    EXPECT_GT(*std::min_element(d.begin(), d.end()), 0.99 * D) << "dt " << dt;
    EXPECT_LT(d.back(), 1.02 * D) << "dt " << dt;
  }
  const std::string soft = "-ib_repulsion_stiffness 0.02 -ts_dt 1e-4 ";
  const std::vector<double> constraint =
      PressedContactDistances(soft + "-ib_contact_treatment constraint");
  const std::vector<double> spring = PressedContactDistances(soft);
  ASSERT_EQ(constraint.size(), 6u);
  ASSERT_EQ(spring.size(), 6u);
  EXPECT_GT(*std::min_element(constraint.begin(), constraint.end()), 0.99 * D);
  EXPECT_LT(*std::max_element(spring.begin(), spring.end()), 0.98 * D);
}

TEST(RodsInContact, TheMultirateStepRunsPressedRodsAtTenTimesTheOldLimitWithoutPenetration) {
  // -ts_type mri: the fluid twice per step of 2e-4 s (ten times the step at which the scheme
  // before stops), the rods and their contact in 10 substeps of 2e-5 s with the Jacobian at
  // every substep (the default). With the Jacobian kept over 2 substeps, pairs that come into
  // contact in between meet the spring explicitly: it stops itself.
  const double D = 0.3125;
  const std::string mri = "-allow_unused_options -ts_type mri -ts_dt 2e-4 -ts_mri_substeps 10 ";
  const std::vector<double> d = PressedContactDistances(mri);
  ASSERT_EQ(d.size(), 6u);
  EXPECT_GT(*std::min_element(d.begin(), d.end()), 0.99 * D);
  EXPECT_TRUE(PressedContactDistances(mri + "-ts_mri_jacobian_lag 2").empty());
}

TEST(RodsInContact, ContactTolerancesHoldForStepsThatStartInContactOnly) {
  // Adaptive steps of the pressed rods (the constraint at c_r = 2, as above) over 4 ms: with
  // -ib_contact_rtol/atol 4x -ts_rtol/atol they take fewer steps and still do not penetrate.
  // Two flagella 3 um apart (D = 0.3125 um) never touch: the contact tolerances change no
  // step of theirs, to the last bit.
  const double D = 0.3125;
  const std::string adaptive = "-ts_adapt_type dsp -ts_rtol 1e-6 -ts_atol 1e-6 -ts_dt 2e-5 ";
  const std::string looser = "-ib_contact_rtol 4e-6 -ib_contact_atol 4e-6 ";
  const std::string pressed = kPressed +
                              "-ib_repulsion_stiffness 2 -ib_contact_treatment constraint "
                              "-ts_max_time 4e-3 " +
                              adaptive;
  const Outcome tight = RunScene(pressed), loose = RunScene(pressed + looser);
  ASSERT_FALSE(tight.stopped) << tight.reason;
  ASSERT_FALSE(loose.stopped) << loose.reason;
  std::printf("pressed rods, 4 ms: %d steps, %d with the contact tolerances\n", (int)tight.steps,
              (int)loose.steps);
  EXPECT_LT(loose.steps, 0.8 * tight.steps);
  EXPECT_GT(ContactDistance(loose), 0.99 * D);
  const std::string apart = "-rods 2 -rod0_motor_position 3.5,5,2 -rod1_motor_position 6.5,5,2 "
                            "-ib_repulsion_distance 0.3125 -ts_type rosw -ts_rosw_type 2m "
                            "-ts_max_time 3e-3 " +
                            adaptive;
  const Outcome a = RunScene(apart), b = RunScene(apart + looser),
                c = RunScene(apart + "-ts_rtol 4e-6 -ts_atol 4e-6");
  ASSERT_FALSE(a.stopped) << a.reason;
  std::printf("flagella apart, 3 ms: %d steps, %d with the contact tolerances, %d at theirs\n",
              (int)a.steps, (int)b.steps, (int)c.steps);
  EXPECT_LT(c.steps, 0.8 * a.steps); // the tolerance holds the steps
  EXPECT_EQ(a.steps, b.steps);
  for (size_t r = 0; r < 2; ++r)
    for (size_t k = 0; k < a.nodes[r].size(); ++k) ASSERT_EQ(a.nodes[r].X[k], b.nodes[r].X[k]);
}

// Observed orders in dt of a fixed-step TS type: errors at the end of 2 ms (the rod coiling
// from straight) at dt, dt/2, dt/4 against a run at dt/16.
std::vector<double> ObservedOrders(const std::string &type, double dt) {
  const double t_end = 2e-3;
  const auto reference = RunScene(Fixed(type, dt / 16, t_end)).nodes;
  std::vector<double> errors, orders;
  for (double step : {dt, dt / 2, dt / 4}) {
    const Outcome out = RunScene(Fixed(type, step, t_end));
    EXPECT_FALSE(out.stopped) << out.reason;
    errors.push_back(MaxPositionDifference(out.nodes, reference));
  }
  for (size_t i = 0; i + 1 < errors.size(); ++i) {
    orders.push_back(std::log2(errors[i] / errors[i + 1]));
    std::printf("%s, dt %.3g: error %.3e um, observed order %.2f\n", type.c_str(), dt / (1 << i),
                errors[i], orders.back());
  }
  return orders;
}

TEST(Convergence, SplitRosenbrockIsSecondOrderInDt) {
  // The two-stage Rosenbrock-W type: second order, reduced to ~1.7 by the stiff modes (which
  // stay in the stiff regime, |lambda| dt >> 1, at every dt here).
  for (double order : ObservedOrders("rosw -ts_rosw_type 2m", 1e-5)) {
    EXPECT_GT(order, 1.5);
    EXPECT_LT(order, 2.5);
  }
  // Its one-stage sibling is first order.
  for (double order : ObservedOrders("rosw -ts_rosw_type theta1", 1e-5)) {
    EXPECT_GT(order, 0.8);
    EXPECT_LT(order, 1.3);
  }
}

TEST(Convergence, MultirateStepConvergesInItsStep) {
  // -ts_type mri with 4 substeps per step: second order for a slow part without stiff modes,
  // but G - L holds the node-scale response that the line mobility of L overestimates (twice,
  // by -ib_local_mobility_scale), and the frozen forcing reduces the order (observed 1.4 and
  // 1.6; SPEED_ACCURACY.md section 5).
  for (double order : ObservedOrders("mri -ts_mri_substeps 4", 2e-5)) {
    EXPECT_GT(order, 1.1);
    EXPECT_LT(order, 2.5);
  }
}

TEST(Convergence, FullyImplicitEulerMatchesExplicitEuler) {
  // Backward Euler through SNES (Newton with the local part's Jacobian) and explicit Euler
  // are both first order: at the same small dt they agree to O(dt), and halving dt halves
  // the difference.
  const double t_end = 1e-3;
  std::vector<double> differences;
  for (double dt : {4e-6, 2e-6}) {
    const Outcome be = RunScene(Fixed("beuler", dt, t_end) + " -snes_rtol 1e-10 -snes_atol 1e-12");
    const Outcome fe = RunScene(Fixed("euler", dt, t_end));
    ASSERT_FALSE(be.stopped) << be.reason;
    ASSERT_FALSE(fe.stopped) << fe.reason;
    differences.push_back(MaxPositionDifference(be.nodes, fe.nodes));
  }
  const double order = std::log2(differences[0] / differences[1]);
  std::printf("backward vs forward Euler: %.3e, %.3e um, order %.2f\n", differences[0],
              differences[1], order);
  EXPECT_GT(order, 0.8);
  EXPECT_LT(order, 1.3);
}

} // namespace
