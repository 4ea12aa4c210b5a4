// Tests of the rod options, the motor, the state Vec layer and the local drag model,
// including the relaxation of a free rod to the rest helix of eq. 10 (options/rest_helix.opts).
#include "rod/diagnostics.hpp"
#include "rod/rod_drag.hpp"

#include <gtest/gtest.h>
#include <petscsys.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

using namespace flagella;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

const double pi = std::acos(-1.0);
const double h_paper = 10.0 / 128;

// Makes a fresh options database (holding `args`) the default for the lifetime of the
// object, so tests neither see the command line nor leak options into each other.
class ScopedOptions {
public:
  explicit ScopedOptions(const std::string &args, const char *file = nullptr) {
    PetscCallAbort(PETSC_COMM_SELF, PetscOptionsCreate(&options_));
    if (file) {
      const std::string path = std::string(FLAGELLA_SOURCE_DIR) + "/" + file;
      PetscCallAbort(PETSC_COMM_SELF,
                     PetscOptionsInsertFile(PETSC_COMM_SELF, options_, path.c_str(), PETSC_TRUE));
    }
    PetscCallAbort(PETSC_COMM_SELF, PetscOptionsInsertString(options_, args.c_str()));
    PetscCallAbort(PETSC_COMM_SELF, PetscOptionsPush(options_));
  }
  ~ScopedOptions() {
    PetscCallAbort(PETSC_COMM_SELF, PetscOptionsPop());
    PetscCallAbort(PETSC_COMM_SELF, PetscOptionsDestroy(&options_));
  }

private:
  PetscOptions options_ = nullptr;
};

// Runs f with PETSc errors returned instead of aborting; returns the error code.
template <class F> PetscErrorCode Catch(F &&f) {
  PetscCallAbort(PETSC_COMM_SELF, PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  const PetscErrorCode ierr = f();
  PetscCallAbort(PETSC_COMM_SELF, PetscPopErrorHandler());
  return ierr;
}

PetscErrorCode ReadRods(PetscInt K, PetscReal h, RodSet &rods) {
  return RodSetFromOptions(PETSC_COMM_SELF, K, h, rods);
}

struct HelixErrors {
  double radius, pitch; // relative errors against eq. 10
  int handedness;
  double energy, max_quaternion_defect, wall;
};

// Relaxes one rod read from the current options and measures the helix of its centre line.
HelixErrors Relax(RodSet &rods, Vec *Y_out = nullptr) {
  LocalDrag drag;
  Vec Y;
  PetscCallAbort(PETSC_COMM_SELF, ReadRods(1, h_paper, rods));
  PetscCallAbort(PETSC_COMM_SELF, LocalDragFromOptions(PETSC_COMM_SELF, drag));
  PetscCallAbort(PETSC_COMM_SELF, RodStateCreate(PETSC_COMM_SELF, rods, &Y));
  PetscCallAbort(PETSC_COMM_SELF, RodStateSetInitial(rods, 0, Y));
  const double start = MPI_Wtime();
  PetscCallAbort(PETSC_COMM_SELF, RodRelax(rods, drag, Y, nullptr, nullptr, nullptr));
  HelixErrors e{};
  e.wall = MPI_Wtime() - start;
  std::vector<RodNodes> nodes;
  PetscCallAbort(PETSC_COMM_SELF, RodStateGetNodes(rods, Y, nodes));
  const RodParams &p = rods.rods[0];
  const double kappa = p.material.kappa1, tau = p.material.tau;
  const double r = kappa / (kappa * kappa + tau * tau);
  const double pitch = 2 * pi * std::abs(tau) / (kappa * kappa + tau * tau);
  const HelixGeometry g = MeasureHelix(nodes[0].X, 0, nodes[0].size() - 1);
  e.radius = g.radius / r - 1;
  e.pitch = g.pitch / pitch - 1;
  e.handedness = g.handedness;
  e.energy = ElasticEnergy(p.material, p.ds, nodes[0]);
  for (const Quaterniond &q : nodes[0].q) {
    e.max_quaternion_defect = std::max(e.max_quaternion_defect, std::abs(q.norm() - 1));
  }
  std::printf("  ds = %.6f um, M = %d: radius %.6f um (rel err %+.2e), pitch %.6f um (%+.2e), "
              "handedness %+d, energy %.2e, wall %.2f s\n",
              p.ds, (int)p.M, g.radius, e.radius, g.pitch, e.pitch, g.handedness, e.energy, e.wall);
  if (Y_out)
    *Y_out = Y;
  else
    PetscCallAbort(PETSC_COMM_SELF, VecDestroy(&Y));
  return e;
}

} // namespace

TEST(RodOptions, DefaultsAreTableI) {
  ScopedOptions options("");
  RodSet rods;
  ASSERT_EQ(ReadRods(2, h_paper, rods), 0);
  ASSERT_EQ(rods.rods.size(), 2u);
  EXPECT_EQ(rods.offset, (std::vector<PetscInt>{0, 155, 310}));
  for (const RodParams &p : rods.rods) {
    EXPECT_EQ(p.M, 155); // 6 um / (h/2) = 153.6 -> 154 segments
    EXPECT_DOUBLE_EQ(p.ds, 6.0 / 154);
    EXPECT_DOUBLE_EQ(p.length, 6.0);
    EXPECT_DOUBLE_EQ(p.material.a1, 3.5e-3);
    EXPECT_DOUBLE_EQ(p.material.a3, 3.5e-3);
    EXPECT_DOUBLE_EQ(p.material.b2, 0.8);
    EXPECT_DOUBLE_EQ(p.material.kappa1, 1.3057);
    EXPECT_DOUBLE_EQ(p.material.kappa2, 0);
    EXPECT_DOUBLE_EQ(p.material.tau, -2.1475); // left-handed
    EXPECT_EQ(p.material.twist_energy, TwistEnergy::Standard);
    EXPECT_EQ(p.motor_position, Vector3d::Zero());
    EXPECT_LT((p.motor->AngularVelocity(0) - 2 * pi * 100 * Vector3d::UnitZ()).norm(), 1e-12);
  }
}

TEST(RodOptions, PerRodOverrides) {
  ScopedOptions options("-rod_handedness left -rod1_handedness right -rod_a1 1e-3 -rod0_a1 2e-3 "
                        "-rod_length 3 -rod_ds 0.05 -rod1_motor_position 1,2,3 "
                        "-rod1_motor_axis 0,0,2 -rod0_motor_frequency -50 "
                        "-rod1_twist_energy double_well -rod0_kappa2 0.25");
  RodSet rods;
  ASSERT_EQ(ReadRods(2, h_paper, rods), 0);
  const RodParams &p0 = rods.rods[0], &p1 = rods.rods[1];
  EXPECT_DOUBLE_EQ(p0.material.tau, -2.1475);
  EXPECT_DOUBLE_EQ(p1.material.tau, 2.1475);
  EXPECT_DOUBLE_EQ(p0.material.a1, 2e-3);
  EXPECT_DOUBLE_EQ(p1.material.a1, 1e-3);
  EXPECT_DOUBLE_EQ(p0.material.kappa2, 0.25);
  EXPECT_DOUBLE_EQ(p1.material.kappa2, 0);
  EXPECT_EQ(p0.material.twist_energy, TwistEnergy::Standard);
  EXPECT_EQ(p1.material.twist_energy, TwistEnergy::DoubleWell);
  EXPECT_EQ(p0.M, 61);
  EXPECT_DOUBLE_EQ(p0.ds, 0.05);
  EXPECT_EQ(rods.offset, (std::vector<PetscInt>{0, 61, 122}));
  EXPECT_EQ(p0.motor_position, Vector3d::Zero());
  EXPECT_EQ(p1.motor_position, Vector3d(1, 2, 3));
  EXPECT_LT((p0.motor->AngularVelocity(0) + 2 * pi * 50 * Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_LT((p1.motor->AngularVelocity(0) - 2 * pi * 100 * Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(RodOptions, DsIsRoundedToDivideTheLength) {
  ScopedOptions options("-rod_length 1 -rod_ds 0.3");
  RodSet rods;
  ASSERT_EQ(ReadRods(1, h_paper, rods), 0);
  EXPECT_EQ(rods.rods[0].M, 4);
  EXPECT_DOUBLE_EQ(rods.rods[0].ds, 1.0 / 3);
}

TEST(RodOptions, BadValuesAreErrors) {
  const struct {
    const char *args;
    PetscErrorCode code;
  } cases[] = {
      {"-rod_a1 -1", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod2_b3 0", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_a3 nan", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_length -6", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_ds 0", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod1_ds 5", PETSC_ERR_ARG_OUTOFRANGE}, // 6/5 -> 1 segment: fewer than 3 nodes
      {"-rod_tau -2", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_twist_energy double_well -rod_tau 0", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod1_motor_axis 0,0,0", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_motor_position 1,2", PETSC_ERR_ARG_SIZ},
      {"-rod_handedness sideways", PETSC_ERR_USER},   // PETSc's code for an unknown enum value
      {"-rod_motor_law torque", PETSC_ERR_ARG_WRONG}, // a torque law without a torque
      {"-rod_motor_law torque -rod0_motor_torque 1e-3", PETSC_ERR_ARG_WRONG}, // rod 1 has none
      {"-rod_motor_law curve -rod_motor_zero_load_frequency 300", PETSC_ERR_ARG_WRONG},
      {"-rod_motor_law curve -rod_motor_stall_torque -1e-3 -rod_motor_zero_load_frequency 300",
       PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_motor_law curve -rod_motor_stall_torque 1e-3 -rod_motor_knee_frequency 300 "
       "-rod_motor_zero_load_frequency 300",
       PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_motor_law curve -rod_motor_stall_torque 1e-3 -rod_motor_knee_frequency -1 "
       "-rod_motor_zero_load_frequency 300",
       PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_motor_law spin", PETSC_ERR_USER},
      {"-rod_hook_length 6", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_hook_length -0.1", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_hook_length 0.1 -rod1_hook_a1 0", PETSC_ERR_ARG_OUTOFRANGE},
      {"-rod_length 0.2 -rod_ds 0.05 -rod_hook_length 0.19", PETSC_ERR_ARG_OUTOFRANGE}, // all
      {"-rod0_motor_torque 1e-3", PETSC_ERR_ARG_WRONG}, // the rate law does not use it
      {"-rod_motor_law torque -rod_motor_torque 1e-3 -rod2_motor_knee_frequency 5",
       PETSC_ERR_ARG_WRONG},
      {"-rod_motor_law torque -rod_motor_torque 1e-3 -rod_motor_direction cw",
       PETSC_ERR_ARG_WRONG}, // for all rods, but no rod's law uses it
  };
  for (const auto &c : cases) {
    ScopedOptions options(c.args);
    RodSet rods;
    EXPECT_EQ(Catch([&] { return ReadRods(3, h_paper, rods); }), c.code) << c.args;
  }
  {
    ScopedOptions options(""); // no grid spacing and no -rod_ds
    RodSet rods;
    EXPECT_EQ(Catch([&] { return ReadRods(1, 0, rods); }), PETSC_ERR_ARG_OUTOFRANGE);
  }
  for (const char *args : {"-drag_translational 0", "-drag_rotational -1e-4"}) {
    ScopedOptions options(args);
    LocalDrag drag;
    EXPECT_EQ(Catch([&] { return LocalDragFromOptions(PETSC_COMM_SELF, drag); }),
              PETSC_ERR_ARG_OUTOFRANGE)
        << args;
  }
  {
    ScopedOptions options("");
    RodSet rods;
    ASSERT_EQ(ReadRods(1, h_paper, rods), 0);
    Vec Y;
    ASSERT_EQ(VecCreateSeq(PETSC_COMM_SELF, 10, &Y), 0);
    std::vector<RodNodes> nodes;
    EXPECT_EQ(Catch([&] { return RodStateGetNodes(rods, Y, nodes); }), PETSC_ERR_ARG_SIZ);
    ASSERT_EQ(VecDestroy(&Y), 0);
  }
}

TEST(Motor, TriadFollowsPrescribedRotation) {
  for (const double frequency : {100.0, -100.0, 37.5}) {
    const PrescribedRateMotor motor(Vector3d::UnitZ(), frequency);
    for (const double t : {0.0, 1e-7, 2.5e-3, 0.0123, 1.7, 123.456}) {
      const double wt = 2 * pi * frequency * t;
      const Matrix3d D = TriadFromQuaternion(motor.Orientation(t));
      EXPECT_LT((D.col(0) - Vector3d(std::cos(wt), std::sin(wt), 0)).norm(), 4e-16) << t;
      EXPECT_LT((D.col(1) - Vector3d(-std::sin(wt), std::cos(wt), 0)).norm(), 4e-16) << t;
      EXPECT_LT((D.col(2) - Vector3d::UnitZ()).norm(), 4e-16) << t;
      EXPECT_LT(std::abs(motor.Orientation(t).norm() - 1), 4e-16);
    }
  }
}

TEST(Motor, GeneralAxisFrameAndAngularVelocity) {
  const Vector3d axis = Vector3d(1, -2, 0.5);
  const PrescribedRateMotor motor(axis, 80);
  const Vector3d a = axis.normalized();
  const double dt = 1e-7;
  for (const double t : {0.0, 3e-3, 0.77}) {
    const Matrix3d D = TriadFromQuaternion(motor.Orientation(t));
    EXPECT_LT((D.col(2) - a).norm(), 1e-15);
    EXPECT_NEAR(D.determinant(), 1, 1e-14);
    const Matrix3d dD = (TriadFromQuaternion(motor.Orientation(t + dt)) -
                         TriadFromQuaternion(motor.Orientation(t - dt))) /
                        (2 * dt);
    const Vector3d omega = motor.AngularVelocity(t);
    EXPECT_LT((omega - 2 * pi * 80 * a).norm(), 1e-12);
    for (int i = 0; i < 3; ++i) EXPECT_LT((dD.col(i) - omega.cross(D.col(i))).norm(), 1e-4);
  }
  // D1 turns counterclockwise about the axis: (D1(0) x D1(t)).axis > 0 for small t > 0.
  const Vector3d D1_0 = TriadFromQuaternion(motor.Orientation(0)).col(0);
  const Vector3d D1_t = TriadFromQuaternion(motor.Orientation(1e-3)).col(0);
  EXPECT_GT(D1_0.cross(D1_t).dot(a), 0.4);
}

TEST(RodOptions, MotorLawsAndHook) {
  ScopedOptions options(
      "-rod_motor_law torque -rod_motor_torque 2e-3 -rod1_motor_torque -1e-3 "
      "-rod2_motor_law curve -rod2_motor_stall_torque 1.3e-3 -rod2_motor_knee_frequency 175 "
      "-rod2_motor_zero_load_frequency 300 -rod2_motor_direction cw -rod1_hook_length 0.1 "
      "-rod1_hook_a1 3.5e-5 -rod2_hook_length 0.01");
  RodSet rods;
  ASSERT_EQ(ReadRods(3, h_paper, rods), 0);
  const Motor &m0 = *rods.rods[0].motor, &m1 = *rods.rods[1].motor, &m2 = *rods.rods[2].motor;
  EXPECT_FALSE(m0.Prescribed());
  EXPECT_DOUBLE_EQ(m0.Torque(123), 2e-3);
  EXPECT_DOUBLE_EQ(m1.Torque(-5), -1e-3);
  EXPECT_DOUBLE_EQ(m2.Torque(-2 * pi * 100), -1.3e-3); // clockwise, on the plateau
  EXPECT_DOUBLE_EQ(m2.Rate(), -2 * pi * 300);
  // Hooks: 0.1 um / ds = 2.56 -> 3 segments; 0.01 um rounds to 0, but a hook has one at least.
  EXPECT_EQ(rods.rods[0].material.hook_segments, 0);
  EXPECT_EQ(rods.rods[1].material.hook_segments, 3);
  EXPECT_DOUBLE_EQ(rods.rods[1].material.hook_a1, 3.5e-5);
  EXPECT_DOUBLE_EQ(rods.rods[1].material.hook_a2, 3.5e-3); // the filament's
  EXPECT_EQ(rods.rods[2].material.hook_segments, 1);
}

TEST(Motor, CurveTorqueAndRateOnBothBranches) {
  // Stall 1e-3 up to 100 Hz, zero at 300 Hz; counterclockwise and its mirror image.
  for (const int direction : {1, -1}) {
    const TorqueSpeedCurveMotor motor(Vector3d::UnitZ(), 1e-3, 100, 300, direction);
    const double s = direction, w = 2 * pi;
    EXPECT_DOUBLE_EQ(motor.Torque(s * w * 50), s * 1e-3);
    EXPECT_DOUBLE_EQ(motor.Torque(-s * w * 50), s * 1e-3); // turned backwards: stall torque
    EXPECT_NEAR(motor.Torque(s * w * 200), s * 0.5e-3, 1e-15);
    EXPECT_NEAR(motor.Torque(s * w * 300), 0, 1e-15);
    EXPECT_NEAR(motor.Torque(s * w * 400), -s * 0.5e-3, 1e-15); // driven past zero load
    // The root of zeta omega - T(omega) = rhs on each branch, and T does not increase.
    const double zeta = 1e-5;
    for (const double f : {-20.0, 30.0, 100.0, 150.0, 250.0, 350.0}) {
      const double omega = s * w * f, rhs = zeta * omega - motor.Torque(omega);
      EXPECT_NEAR(motor.SolveRate(rhs, zeta), omega, 1e-9 * w * 300) << f;
      EXPECT_LE(s * motor.Torque(omega + s * w), s * motor.Torque(omega));
    }
  }
  const ConstantTorqueMotor torque(Vector3d::UnitZ(), 2e-3);
  EXPECT_DOUBLE_EQ(torque.SolveRate(1e-3, 1e-5), 300);
}

TEST(Motor, AngleOfTriadAndNodeTriad) {
  const Vector3d axis(1, -2, 0.5);
  const ConstantTorqueMotor motor(axis, 1e-3);
  for (const double theta : {0.0, 0.3, -2.0, 3.1, 7.0}) {
    EXPECT_NEAR(std::remainder(motor.AngleOf(motor.Triad(theta)) - theta, 2 * pi), 0, 1e-14);
    EXPECT_LT((TriadFromQuaternion(motor.Triad(theta)).col(2) - axis.normalized()).norm(), 1e-15);
    // A triad tilted off the axis goes back onto it at the same angle, with the sign of q.
    const Quaterniond tilted =
        Quaterniond(Eigen::AngleAxisd(0.01, Vector3d::UnitX())) * motor.Triad(theta);
    for (const double sign : {1.0, -1.0}) {
      Quaterniond q = tilted;
      q.coeffs() *= sign;
      const Quaterniond p = motor.NodeTriad(0, q);
      EXPECT_GT(p.coeffs().dot(q.coeffs()), 0);
      EXPECT_LT((TriadFromQuaternion(p).col(2) - axis.normalized()).norm(), 1e-15);
      EXPECT_NEAR(std::remainder(motor.AngleOf(p) - theta, 2 * pi), 0, 0.02);
    }
  }
  // The prescribed law's triad at time t is its rate times t.
  const PrescribedRateMotor rate(axis, 100);
  EXPECT_EQ(rate.NodeTriad(0.0123, Quaterniond::Identity()).coeffs(),
            rate.Orientation(0.0123).coeffs());
}

TEST(RodState, LayoutInitialStateAndRoundTrip) {
  ScopedOptions options("-rod_length 1 -rod_ds 0.25 -rod1_length 0.5 -rod1_motor_position 1,2,3 "
                        "-rod1_motor_axis 1,0,0");
  RodSet rods;
  ASSERT_EQ(ReadRods(2, h_paper, rods), 0);
  Vec Y;
  ASSERT_EQ(RodStateCreate(PETSC_COMM_SELF, rods, &Y), 0);
  PetscInt n;
  ASSERT_EQ(VecGetSize(Y, &n), 0);
  EXPECT_EQ(n, 7 * (5 + 3));
  ASSERT_EQ(RodStateSetInitial(rods, 0, Y), 0);
  const PetscScalar *y;
  ASSERT_EQ(VecGetArrayRead(Y, &y), 0);
  // Rod 0, node 2: X = (0, 0, 0.5), q = identity.
  const PetscScalar *node = y + 7 * 2;
  EXPECT_EQ(Vector3d(node[0], node[1], node[2]), Vector3d(0, 0, 0.5));
  EXPECT_EQ(Eigen::Vector4d(node[3], node[4], node[5], node[6]), Eigen::Vector4d(1, 0, 0, 0));
  // Rod 1, node 2 = global node 7: X = (1, 2, 3) + 2 * 0.25 * x-hat, D3 = x-hat.
  node = y + 7 * 7;
  EXPECT_LT((Vector3d(node[0], node[1], node[2]) - Vector3d(1.5, 2, 3)).norm(), 1e-15);
  const Matrix3d D = TriadFromQuaternion(Quaterniond(node[3], node[4], node[5], node[6]));
  EXPECT_LT((D.col(2) - Vector3d::UnitX()).norm(), 1e-15);
  ASSERT_EQ(VecRestoreArrayRead(Y, &y), 0);

  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  std::vector<RodNodes> nodes(2), back;
  for (int r = 0; r < 2; ++r) {
    for (PetscInt k = 0; k < rods.rods[r].M; ++k) {
      nodes[r].X.push_back(Vector3d(g(rng), g(rng), g(rng)));
      nodes[r].q.push_back(Quaterniond(g(rng), g(rng), g(rng), g(rng)));
    }
  }
  ASSERT_EQ(RodStateSetNodes(rods, nodes, Y), 0);
  ASSERT_EQ(RodStateGetNodes(rods, Y, back), 0);
  for (int r = 0; r < 2; ++r) {
    for (std::size_t k = 0; k < nodes[r].size(); ++k) {
      EXPECT_EQ(back[r].X[k], nodes[r].X[k]);
      EXPECT_EQ(back[r].q[k].coeffs(), nodes[r].q[k].coeffs());
    }
  }
  // Renormalization and the motor: unit quaternions, motor node exactly prescribed.
  const double t = 0.0123;
  ASSERT_EQ(RodStateNormalizeAndImposeMotors(rods, t, Y), 0);
  ASSERT_EQ(RodStateGetNodes(rods, Y, back), 0);
  for (int r = 0; r < 2; ++r) {
    EXPECT_EQ(back[r].X[0], rods.rods[r].motor_position);
    EXPECT_EQ(back[r].q[0].coeffs(), rods.rods[r].motor->Orientation(t).coeffs());
    for (std::size_t k = 0; k < nodes[r].size(); ++k) {
      EXPECT_LT(std::abs(back[r].q[k].norm() - 1), 1e-15);
      if (k > 0) {
        EXPECT_EQ(back[r].X[k], nodes[r].X[k]);
      }
    }
  }
  ASSERT_EQ(VecDestroy(&Y), 0);
}

TEST(RodDrag, RightHandSide) {
  ScopedOptions options("-rod_length 1.5 -drag_translational 3e-4 -drag_rotational 5e-5");
  RodSet rods;
  LocalDrag drag;
  ASSERT_EQ(ReadRods(1, h_paper, rods), 0);
  ASSERT_EQ(LocalDragFromOptions(PETSC_COMM_SELF, drag), 0);
  const RodParams &p = rods.rods[0];
  const double t = 0.004;
  Vec Y, Ydot;
  ASSERT_EQ(RodStateCreate(PETSC_COMM_SELF, rods, &Y), 0);
  ASSERT_EQ(VecDuplicate(Y, &Ydot), 0);
  // The stress-free rod: zero rates except the motor node's rotation.
  std::vector<RodNodes> nodes{
      DiscreteRestRod(p.material, p.ds, p.M, p.motor_position, p.motor->Orientation(t))};
  std::vector<RodNodes> rates;
  ASSERT_EQ(RodStateSetNodes(rods, nodes, Y), 0);
  ASSERT_EQ(LocalDragRHS(rods, drag, t, Y, Ydot), 0);
  ASSERT_EQ(RodStateGetNodes(rods, Ydot, rates), 0);
  const Eigen::Vector4d motor_rate = QuaternionRate(p.motor->AngularVelocity(t), nodes[0].q[0]);
  EXPECT_EQ(rates[0].X[0], Vector3d::Zero());
  EXPECT_LT(
      (Eigen::Vector4d(rates[0].q[0].w(), rates[0].q[0].x(), rates[0].q[0].y(), rates[0].q[0].z()) -
       motor_rate)
          .norm(),
      1e-12);
  double max_rate = 0;
  for (std::size_t k = 1; k < nodes[0].size(); ++k) {
    max_rate = std::max({max_rate, rates[0].X[k].norm(), rates[0].q[k].coeffs().norm()});
  }
  EXPECT_LT(max_rate, 1e-7);
  // A perturbed rod: the rates are the loads divided by the drag.
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0, 0.01);
  for (std::size_t k = 1; k < nodes[0].size(); ++k) {
    nodes[0].X[k] += Vector3d(g(rng), g(rng), g(rng));
    nodes[0].q[k].coeffs() += Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng));
    nodes[0].q[k].normalize();
  }
  ASSERT_EQ(RodStateSetNodes(rods, nodes, Y), 0);
  ASSERT_EQ(LocalDragRHS(rods, drag, t, Y, Ydot), 0);
  ASSERT_EQ(RodStateGetNodes(rods, Ydot, rates), 0);
  RodLoads loads;
  loads.Resize(p.M);
  loads.SetZero();
  AddElasticLoads(p.material, p.ds, nodes[0], loads);
  for (std::size_t k = 1; k < nodes[0].size(); ++k) {
    const Vector3d v = loads.f[k] / (drag.zeta_t * p.ds);
    const Eigen::Vector4d qdot = QuaternionRate(loads.n[k] / (drag.zeta_r * p.ds), nodes[0].q[k]);
    EXPECT_LT((rates[0].X[k] - v).norm(), 1e-12 * v.norm());
    EXPECT_LT((Eigen::Vector4d(rates[0].q[k].w(), rates[0].q[k].x(), rates[0].q[k].y(),
                               rates[0].q[k].z()) -
               qdot)
                  .norm(),
              1e-12 * qdot.norm());
  }
  ASSERT_EQ(VecDestroy(&Ydot), 0);
  ASSERT_EQ(VecDestroy(&Y), 0);
}

TEST(RodDrag, MotorNodeExactAndQuaternionsUnitWhileRotating) {
  ScopedOptions options("-rod_length 2 -ts_max_time 0.0125", "options/rest_helix.opts");
  ASSERT_EQ(PetscOptionsSetValue(nullptr, "-rod0_motor_frequency", "100"), 0);
  ASSERT_EQ(PetscOptionsSetValue(nullptr, "-rod0_motor_axis", "0.3,0.2,1"), 0);
  RodSet rods;
  LocalDrag drag;
  Vec Y;
  ASSERT_EQ(ReadRods(1, h_paper, rods), 0);
  ASSERT_EQ(LocalDragFromOptions(PETSC_COMM_SELF, drag), 0);
  ASSERT_EQ(RodStateCreate(PETSC_COMM_SELF, rods, &Y), 0);
  ASSERT_EQ(RodStateSetInitial(rods, 0, Y), 0);
  PetscReal t_end;
  PetscInt steps;
  ASSERT_EQ(RodRelax(rods, drag, Y, nullptr, &t_end, &steps), 0);
  EXPECT_DOUBLE_EQ(t_end, 0.0125); // 1.25 turns
  EXPECT_GT(steps, 5);
  std::vector<RodNodes> nodes;
  ASSERT_EQ(RodStateGetNodes(rods, Y, nodes), 0);
  EXPECT_EQ(nodes[0].X[0], rods.rods[0].motor_position);
  EXPECT_EQ(nodes[0].q[0].coeffs(), rods.rods[0].motor->Orientation(t_end).coeffs());
  double defect = 0;
  for (const Quaterniond &q : nodes[0].q) defect = std::max(defect, std::abs(q.norm() - 1));
  // The rod has been turned by the motor: node 1 follows it, lagging, away from its start.
  const Vector3d D1_start = TriadFromQuaternion(rods.rods[0].motor->Orientation(0)).col(0);
  EXPECT_LT(TriadFromQuaternion(nodes[0].q[1]).col(0).dot(D1_start), 0.9);
  EXPECT_LT(defect, 1e-15);
  ASSERT_EQ(VecDestroy(&Y), 0);
}

TEST(RodRelax, RestHelixFromSceneFile) {
  // options/rest_helix.opts at the default ds = h/2 (6 um rod), and at h/4, h/8 with shorter
  // rods: the relaxed rod is the eq. 10 helix to within 1 %, converging as ds^2.
  const struct {
    const char *args;
  } runs[] = {{""}, {"-rod_ds 0.01953125 -rod_length 3"}, {"-rod_ds 0.009765625 -rod_length 1.5"}};
  double err[3], ds[3];
  for (int i = 0; i < 3; ++i) {
    ScopedOptions options(runs[i].args, "options/rest_helix.opts");
    RodSet rods;
    const HelixErrors e = Relax(rods);
    ds[i] = rods.rods[0].ds;
    err[i] = std::max(std::abs(e.radius), std::abs(e.pitch));
    EXPECT_LT(err[i], 0.01);
    EXPECT_EQ(e.handedness, -1);
    EXPECT_LT(e.energy, 1e-15);
    EXPECT_LT(e.max_quaternion_defect, 1e-15);
    if (i == 0) {
      EXPECT_LT(e.wall, 60.0);
    }
  }
  for (int i = 1; i < 3; ++i) {
    const double order = std::log(err[i - 1] / err[i]) / std::log(ds[i - 1] / ds[i]);
    std::printf("  observed order in ds: %.3f\n", order);
    EXPECT_GE(order, 1.8);
  }
}

TEST(RodRelax, RightHandedRestHelix) {
  ScopedOptions options("-rod_handedness right -rod_length 3", "options/rest_helix.opts");
  RodSet rods;
  const HelixErrors e = Relax(rods);
  EXPECT_LT(std::max(std::abs(e.radius), std::abs(e.pitch)), 0.01);
  EXPECT_EQ(e.handedness, 1);
  EXPECT_LT(e.energy, 1e-15);
}

TEST(RodRelax, DoubleWellKeepsEitherHandedness) {
  // Start from a helix of the wrong radius and pitch of either handedness (kappa and |tau|
  // scaled by 0.8 and 0.7); with eq. 11 each relaxes to the rest helix of its own handedness.
  for (const double sign : {-1.0, 1.0}) {
    ScopedOptions options("-rod_twist_energy double_well -rod_length 3", "options/rest_helix.opts");
    RodSet rods;
    LocalDrag drag;
    Vec Y;
    ASSERT_EQ(ReadRods(1, h_paper, rods), 0);
    ASSERT_EQ(LocalDragFromOptions(PETSC_COMM_SELF, drag), 0);
    const RodParams &p = rods.rods[0];
    RodMaterial start = p.material;
    start.kappa1 *= 0.8;
    start.tau = 0.7 * sign * std::abs(start.tau);
    start.twist_energy = TwistEnergy::Standard;
    std::vector<RodNodes> nodes{
        DiscreteRestRod(start, p.ds, p.M, p.motor_position, p.motor->Orientation(0))};
    ASSERT_EQ(RodStateCreate(PETSC_COMM_SELF, rods, &Y), 0);
    ASSERT_EQ(RodStateSetNodes(rods, nodes, Y), 0);
    ASSERT_EQ(MeasureHelix(nodes[0].X, 0, p.M - 1).handedness, sign > 0 ? 1 : -1);
    ASSERT_GT(ElasticEnergy(p.material, p.ds, nodes[0]), 1e-3);
    ASSERT_EQ(RodRelax(rods, drag, Y, nullptr, nullptr, nullptr), 0);
    ASSERT_EQ(RodStateGetNodes(rods, Y, nodes), 0);
    const double kappa = p.material.kappa1, tau = p.material.tau;
    const double r = kappa / (kappa * kappa + tau * tau);
    const double pitch = 2 * pi * std::abs(tau) / (kappa * kappa + tau * tau);
    const HelixGeometry g = MeasureHelix(nodes[0].X, 0, p.M - 1);
    std::printf("  double well, start %s: radius %.6f um, pitch %.6f um, handedness %+d\n",
                sign > 0 ? "right" : "left", g.radius, g.pitch, g.handedness);
    EXPECT_EQ(g.handedness, sign > 0 ? 1 : -1);
    EXPECT_NEAR(g.radius, r, 0.01 * r);
    EXPECT_NEAR(g.pitch, pitch, 0.01 * pitch);
    EXPECT_LT(ElasticEnergy(p.material, p.ds, nodes[0]), 1e-15);
    ASSERT_EQ(VecDestroy(&Y), 0);
  }
}
