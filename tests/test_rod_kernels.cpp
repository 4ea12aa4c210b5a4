// Tests of the Kirchhoff rod kernels (rod_kernels.hpp): exact balance of the nodal loads,
// second-order consistency with the continuum equilibrium equations (eq. 14-19), invariance
// under rigid motions, the variational force, and the discrete rest rod.
#include "rod/diagnostics.hpp"
#include "rod/rod_kernels.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

using namespace flagella;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

const double pi = std::acos(-1.0);

RodMaterial PaperMaterial() {
  return RodMaterial{};
}

Quaterniond RandomUnitQuaternion(std::mt19937 &rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  return q.normalized();
}

// A rod with random positions (a random walk of step ~ds) and random triads: every strain is
// O(1) or O(1/ds), the hardest case for balance.
RodNodes RandomRod(std::mt19937 &rng, std::size_t M, double ds) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RodNodes nodes;
  nodes.X.resize(M);
  nodes.q.resize(M);
  nodes.X[0] = Vector3d(u(rng), u(rng), u(rng)) * 3.0;
  for (std::size_t k = 0; k < M; ++k) {
    if (k > 0) nodes.X[k] = nodes.X[k - 1] + ds * Vector3d(u(rng), u(rng), u(rng));
    nodes.q[k] = RandomUnitQuaternion(rng);
  }
  return nodes;
}

RodLoads Loads(const RodMaterial &material, double ds, const RodNodes &nodes) {
  RodLoads loads;
  loads.Resize(nodes.size());
  loads.SetZero();
  AddElasticLoads(material, ds, nodes, loads);
  return loads;
}

// --- A smooth analytic configuration: a perturbed helix with perturbed (non-adapted) triads.
Vector3d X_exact(double s) {
  const double r = 0.2067, c = 0.3984; // helix radius and arc length per radian
  return Vector3d(r * std::cos(s / c) + 0.05 * std::sin(2.0 * s),
                  r * std::sin(s / c) + 0.03 * std::cos(1.3 * s),
                  0.85 * s + 0.02 * std::sin(0.7 * s));
}

Matrix3d D_exact(double s) {
  const double alpha = 1.1 * s + 0.2 * std::sin(s);
  const double beta = 0.5 + 0.3 * std::cos(0.8 * s);
  const double gamma = -2.0 * s + 0.1 * std::sin(1.7 * s);
  return (Eigen::AngleAxisd(alpha, Vector3d::UnitZ()) * Eigen::AngleAxisd(beta, Vector3d::UnitY()) *
          Eigen::AngleAxisd(gamma, Vector3d::UnitZ()))
      .toRotationMatrix();
}

// Sixth-order central difference of a smooth function of s.
template <class T> T Derivative(const std::function<T(double)> &g, double s, double h) {
  return (45.0 * (g(s + h) - g(s - h)) - 9.0 * (g(s + 2 * h) - g(s - 2 * h)) +
          (g(s + 3 * h) - g(s - 3 * h))) /
         (60.0 * h);
}

struct ContinuumRod {
  Vector3d F, N, X_prime;
};

ContinuumRod Continuum(const RodMaterial &m, double s) {
  const double h = 1e-2;
  const Matrix3d D = D_exact(s);
  const Matrix3d D_prime = Derivative<Matrix3d>(D_exact, s, h);
  const Vector3d X_prime = Derivative<Vector3d>(X_exact, s, h);
  const Vector3d Omega(D_prime.col(1).dot(D.col(2)), D_prime.col(2).dot(D.col(0)),
                       D_prime.col(0).dot(D.col(1)));
  const Vector3d F_comp(m.b1 * D.col(0).dot(X_prime), m.b2 * D.col(1).dot(X_prime),
                        m.b3 * (D.col(2).dot(X_prime) - 1));
  const Vector3d N_comp(m.a1 * (Omega[0] - m.kappa1), m.a2 * (Omega[1] - m.kappa2),
                        TwistMoment(m, Omega[2]));
  return {D * F_comp, D * N_comp, X_prime};
}

// The continuum loads applied to the fluid per unit length: dF/ds = -f (eq. 14) and
// dN/ds + X' x F = -n (eq. 15).
void ContinuumLoads(const RodMaterial &m, double s, Vector3d &f_fluid, Vector3d &n_fluid) {
  const double h = 2e-2;
  const std::function<Vector3d(double)> F = [&](double x) { return Continuum(m, x).F; };
  const std::function<Vector3d(double)> N = [&](double x) { return Continuum(m, x).N; };
  const ContinuumRod c = Continuum(m, s);
  f_fluid = Derivative<Vector3d>(F, s, h);
  n_fluid = Derivative<Vector3d>(N, s, h) + c.X_prime.cross(c.F);
}

RodNodes SampleAnalytic(double length, double ds) {
  const std::size_t M = static_cast<std::size_t>(std::lround(length / ds)) + 1;
  RodNodes nodes;
  for (std::size_t k = 0; k < M; ++k) {
    nodes.X.push_back(X_exact(k * ds));
    nodes.q.push_back(QuaternionFromTriad(D_exact(k * ds)));
  }
  return nodes;
}

// Max over nodes with s_k in [0.5, 1.5] of |load_k/ds - continuum|, relative to the max
// continuum magnitude there.
void ConsistencyErrors(const RodMaterial &m, double ds, double &err_f, double &err_n) {
  const RodNodes nodes = SampleAnalytic(2.0, ds);
  const RodLoads loads = Loads(m, ds, nodes);
  double max_f = 0, max_n = 0;
  err_f = err_n = 0;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const double s = k * ds;
    if (s < 0.5 - 1e-12 || s > 1.5 + 1e-12) continue;
    Vector3d f_c, n_c;
    ContinuumLoads(m, s, f_c, n_c);
    max_f = std::max(max_f, f_c.norm());
    max_n = std::max(max_n, n_c.norm());
    err_f = std::max(err_f, (loads.f[k] / ds - f_c).norm());
    err_n = std::max(err_n, (loads.n[k] / ds - n_c).norm());
  }
  err_f /= max_f;
  err_n /= max_n;
}

void CheckSecondOrder(const RodMaterial &m, const char *name) {
  const double ds[] = {0.04, 0.02, 0.01, 0.005};
  double ef[4], en[4];
  for (int i = 0; i < 4; ++i) {
    ConsistencyErrors(m, ds[i], ef[i], en[i]);
    std::printf("  %s ds = %.4f  rel err f = %.3e  n = %.3e\n", name, ds[i], ef[i], en[i]);
  }
  for (int i = 1; i < 4; ++i) {
    const double order_f = std::log2(ef[i - 1] / ef[i]);
    const double order_n = std::log2(en[i - 1] / en[i]);
    std::printf("  %s order f = %.3f  n = %.3f\n", name, order_f, order_n);
    EXPECT_GE(order_f, 1.8);
    EXPECT_LE(order_f, 2.3);
    EXPECT_GE(order_n, 1.8);
    EXPECT_LE(order_n, 2.3);
  }
  EXPECT_LT(ef[3], 1e-3);
  EXPECT_LT(en[3], 1e-3);
}

} // namespace

TEST(RodKernels, QuaternionTriadRoundTrip) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 100; ++trial) {
    const Quaterniond q = RandomUnitQuaternion(rng);
    const Matrix3d D = TriadFromQuaternion(q);
    EXPECT_LT((D.transpose() * D - Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(D.determinant(), 1.0, 1e-14);
    const Quaterniond p = QuaternionFromTriad(D);
    EXPECT_LT((TriadFromQuaternion(p) - D).norm(), 1e-14);
    EXPECT_NEAR(std::abs(p.coeffs().dot(q.coeffs())), 1.0, 1e-14);
  }
}

TEST(RodKernels, MidpointIsHalfRotation) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 100; ++trial) {
    const Quaterniond q_k = RandomUnitQuaternion(rng), q_k1 = RandomUnitQuaternion(rng);
    const Matrix3d D_k = TriadFromQuaternion(q_k), D_k1 = TriadFromQuaternion(q_k1);
    const Matrix3d A = D_k1 * D_k.transpose(); // = sum_i D_i^{k+1} (D_i^k)^T
    const Eigen::AngleAxisd aa(A);
    const Matrix3d sqrtA = Eigen::AngleAxisd(0.5 * aa.angle(), aa.axis()).toRotationMatrix();
    const Matrix3d D_half = TriadFromQuaternion(MidpointQuaternion(q_k, q_k1));
    EXPECT_LT((D_half - sqrtA * D_k).norm(), 1e-12);
    EXPECT_LT((sqrtA * sqrtA - A).norm(), 1e-12);
    // The sign of a quaternion does not matter.
    const Quaterniond minus(-q_k1.w(), -q_k1.x(), -q_k1.y(), -q_k1.z());
    EXPECT_LT((TriadFromQuaternion(MidpointQuaternion(q_k, minus)) - D_half).norm(), 1e-14);
  }
}

TEST(RodKernels, QuaternionRateIsWorldAngularVelocity) {
  std::mt19937 rng(3);
  const Quaterniond q = RandomUnitQuaternion(rng);
  const Vector3d omega(0.3, -1.2, 0.7);
  const double dt = 1e-6;
  const Eigen::Vector4d rate = QuaternionRate(omega, q);
  Quaterniond q_dt;
  q_dt.coeffs() << q.x() + dt * rate[1], q.y() + dt * rate[2], q.z() + dt * rate[3],
      q.w() + dt * rate[0];
  const Matrix3d dD = (TriadFromQuaternion(q_dt) - TriadFromQuaternion(q)) / dt;
  const Matrix3d D = TriadFromQuaternion(q);
  for (int i = 0; i < 3; ++i) EXPECT_LT((dD.col(i) - omega.cross(D.col(i))).norm(), 1e-5);
  EXPECT_NEAR(rate.dot(Eigen::Vector4d(q.w(), q.x(), q.y(), q.z())), 0.0, 1e-15);
}

TEST(RodKernels, LoadsBalanceOnRandomConfigurations) {
  std::mt19937 rng(4);
  for (const TwistEnergy twist : {TwistEnergy::Standard, TwistEnergy::DoubleWell}) {
    RodMaterial m = PaperMaterial();
    m.twist_energy = twist;
    m.kappa2 = 0.4;
    for (int trial = 0; trial < 20; ++trial) {
      const double ds = 0.039;
      const RodNodes nodes = RandomRod(rng, 40, ds);
      const RodLoads loads = Loads(m, ds, nodes);
      Vector3d sum_f = Vector3d::Zero(), sum_torque = Vector3d::Zero();
      double scale_f = 0, scale_torque = 0;
      for (std::size_t k = 0; k < nodes.size(); ++k) {
        sum_f += loads.f[k];
        sum_torque += nodes.X[k].cross(loads.f[k]) + loads.n[k];
        scale_f += loads.f[k].norm();
        scale_torque += nodes.X[k].norm() * loads.f[k].norm() + loads.n[k].norm();
      }
      EXPECT_GT(scale_f, 1.0);
      EXPECT_LT(sum_f.norm() / scale_f, 1e-15);
      EXPECT_LT(sum_torque.norm() / scale_torque, 1e-15);
    }
  }
}

TEST(RodKernels, LoadsConvergeAtSecondOrderStandardTwist) {
  CheckSecondOrder(PaperMaterial(), "standard");
}

TEST(RodKernels, LoadsConvergeAtSecondOrderDoubleWell) {
  RodMaterial m = PaperMaterial();
  m.twist_energy = TwistEnergy::DoubleWell;
  m.kappa2 = 0.3;
  // D1'.D2 of the analytic triad changes sign nowhere in [0.5, 1.5].
  for (double s = 0.4; s <= 1.6; s += 0.01) {
    const Matrix3d D = D_exact(s);
    const Matrix3d D_prime = Derivative<Matrix3d>(D_exact, s, 1e-2);
    ASSERT_GT(std::abs(D_prime.col(0).dot(D.col(1))), 0.1);
  }
  CheckSecondOrder(m, "double well");
}

TEST(RodKernels, LoadsAreInvariantUnderRigidMotions) {
  std::mt19937 rng(5);
  const RodMaterial m = PaperMaterial();
  const double ds = 0.05;
  for (int trial = 0; trial < 10; ++trial) {
    const RodNodes nodes = trial < 5 ? RandomRod(rng, 30, ds) : SampleAnalytic(1.5, ds);
    const RodLoads loads = Loads(m, ds, nodes);
    const Quaterniond Q = RandomUnitQuaternion(rng);
    const Matrix3d R = Q.toRotationMatrix();
    const Vector3d c(4.0, -2.5, 7.25);
    RodNodes moved = nodes;
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      moved.X[k] = R * nodes.X[k] + c;
      moved.q[k] = Q * nodes.q[k];
    }
    const RodLoads moved_loads = Loads(m, ds, moved);
    RodNodes translated = nodes;
    for (auto &X : translated.X) X += c;
    const RodLoads translated_loads = Loads(m, ds, translated);
    double scale = 0, err_rot = 0, err_trans = 0;
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      scale = std::max({scale, loads.f[k].norm(), loads.n[k].norm()});
      err_rot = std::max({err_rot, (moved_loads.f[k] - R * loads.f[k]).norm(),
                          (moved_loads.n[k] - R * loads.n[k]).norm()});
      err_trans = std::max({err_trans, (translated_loads.f[k] - loads.f[k]).norm(),
                            (translated_loads.n[k] - loads.n[k]).norm()});
    }
    EXPECT_LT(err_rot / scale, 1e-12);
    EXPECT_LT(err_trans / scale, 1e-12);
    EXPECT_NEAR(ElasticEnergy(m, ds, moved), ElasticEnergy(m, ds, nodes),
                1e-12 * ElasticEnergy(m, ds, nodes));
  }
}

TEST(RodKernels, ForceIsMinusEnergyGradient) {
  // E depends on X only through the F terms, so f_k = -dE/dX_k exactly.
  std::mt19937 rng(6);
  const RodMaterial m = PaperMaterial();
  const double ds = 0.05;
  const RodNodes nodes = SampleAnalytic(1.0, ds);
  const RodLoads loads = Loads(m, ds, nodes);
  const double h = 1e-6;
  for (std::size_t k : {std::size_t(0), std::size_t(7), nodes.size() - 1}) {
    for (int d = 0; d < 3; ++d) {
      RodNodes plus = nodes, minus = nodes;
      plus.X[k][d] += h;
      minus.X[k][d] -= h;
      const double dE = (ElasticEnergy(m, ds, plus) - ElasticEnergy(m, ds, minus)) / (2 * h);
      EXPECT_NEAR(loads.f[k][d], -dE, 1e-7 * loads.f[k].norm() + 1e-9);
    }
  }
}

TEST(RodKernels, HookSegmentsUseTheHooksModuli) {
  // A straight rod bent by the same angle at one half point: inside the hook (k = 1 < 3) its
  // moment is hook_a1 times the curvature about a straight rest, outside it a1 times the
  // curvature minus kappa1; both rods are otherwise stress-free where they are straight.
  RodMaterial m = PaperMaterial();
  m.hook_segments = 3, m.hook_a1 = 3.5e-5, m.hook_a2 = 7e-5;
  const double ds = 0.05, bend = 0.02; // rad
  for (const std::size_t k : {std::size_t(1), std::size_t(6)}) {
    const RodMaterial here = SegmentMaterial(m, k);
    const bool hook = k < 3;
    EXPECT_DOUBLE_EQ(here.a1, hook ? 3.5e-5 : m.a1);
    EXPECT_DOUBLE_EQ(here.a2, hook ? 7e-5 : m.a2);
    EXPECT_DOUBLE_EQ(here.a3, m.a3);
    EXPECT_DOUBLE_EQ(here.kappa1, hook ? 0 : m.kappa1);
    EXPECT_DOUBLE_EQ(here.tau, hook ? 0 : m.tau);
    const Quaterniond q0 = Quaterniond::Identity();
    const Quaterniond q1(Eigen::AngleAxisd(bend, Vector3d::UnitX()));
    const HalfPoint hp =
        ComputeHalfPoint(here, ds, Vector3d::Zero(),
                         ds * TriadFromQuaternion(MidpointQuaternion(q0, q1)).col(2), q0, q1);
    const double curvature = 2 * std::sin(bend / 2) / ds; // what the strains measure
    EXPECT_NEAR(hp.Omega[0], curvature, 1e-12);
    EXPECT_NEAR(hp.N_comp[0], here.a1 * (curvature - here.kappa1), 1e-15);
  }
  // The discrete rest rod is straight and untwisted along the hook, stress-free everywhere.
  const RodNodes rest = DiscreteRestRod(m, ds, 20, Vector3d::Zero(), Quaterniond::Identity());
  for (int k = 0; k <= 3; ++k) EXPECT_LT((rest.q[k].coeffs() - rest.q[0].coeffs()).norm(), 1e-15);
  EXPECT_GT((rest.q[4].coeffs() - rest.q[0].coeffs()).norm(), 0.05); // the filament's helix
  const RodLoads loads = Loads(m, ds, rest);
  for (std::size_t k = 0; k < rest.size(); ++k) {
    EXPECT_LT(loads.f[k].norm(), 1e-12) << k;
    EXPECT_LT(loads.n[k].norm(), 1e-12) << k;
  }
  // The energy of the hook bent at half point 1 + 1/2 (the rest of the rod turned rigidly, the
  // bent segment along its midpoint triad: no shear) uses the hook's modulus too.
  const Eigen::AngleAxisd turn(0.02, Vector3d::UnitX()), half(0.01, Vector3d::UnitX());
  RodNodes bent = rest;
  for (std::size_t k = 2; k < bent.size(); ++k) {
    bent.q[k] = Quaterniond(turn) * rest.q[k];
    bent.X[k] = rest.X[1] + ds * (half * Vector3d::UnitZ()) + turn * (rest.X[k] - rest.X[2]);
  }
  const double w = 2 * std::sin(0.01) / ds;
  EXPECT_NEAR(ElasticEnergy(m, ds, bent), 0.5 * ds * m.hook_a1 * w * w,
              1e-9 * m.hook_a1 * w * w * ds);
}

TEST(RodKernels, EnergyOfAnalyticRodConvergesToIntegral) {
  const RodMaterial m = PaperMaterial();
  // Reference: the eq. 9 integral of the analytic configuration by composite Simpson.
  const double length = 1.0;
  const int n = 400;
  double E_ref = 0;
  for (int i = 0; i <= n; ++i) {
    const double s = length * i / n;
    const double h = 1e-2;
    const Matrix3d D = D_exact(s);
    const Matrix3d D_prime = Derivative<Matrix3d>(D_exact, s, h);
    const Vector3d X_prime = Derivative<Vector3d>(X_exact, s, h);
    const Vector3d Omega(D_prime.col(1).dot(D.col(2)), D_prime.col(2).dot(D.col(0)),
                         D_prime.col(0).dot(D.col(1)));
    const Vector3d e(D.col(0).dot(X_prime), D.col(1).dot(X_prime), D.col(2).dot(X_prime) - 1);
    const double density =
        0.5 * (m.a1 * std::pow(Omega[0] - m.kappa1, 2) + m.a2 * std::pow(Omega[1] - m.kappa2, 2) +
               m.a3 * std::pow(Omega[2] - m.tau, 2) + m.b1 * e[0] * e[0] + m.b2 * e[1] * e[1] +
               m.b3 * e[2] * e[2]);
    const double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    E_ref += w * density * length / (3 * n);
  }
  double err[3];
  const double ds[] = {0.02, 0.01, 0.005};
  for (int i = 0; i < 3; ++i) {
    err[i] = std::abs(ElasticEnergy(m, ds[i], SampleAnalytic(length, ds[i])) - E_ref) / E_ref;
  }
  EXPECT_GE(std::log2(err[0] / err[1]), 1.8);
  EXPECT_GE(std::log2(err[1] / err[2]), 1.8);
  EXPECT_LT(err[2], 1e-4);
}

TEST(RodKernels, DiscreteRestRodIsStressFree) {
  for (const double sign : {-1.0, 1.0}) {
    for (const TwistEnergy twist : {TwistEnergy::Standard, TwistEnergy::DoubleWell}) {
      RodMaterial m = PaperMaterial();
      m.twist_energy = twist;
      m.tau = sign * 2.1475;
      const double ds = 10.0 / 256;
      const Quaterniond q0(Eigen::AngleAxisd(0.3, Vector3d(1, 2, 3).normalized()));
      const RodNodes nodes = DiscreteRestRod(m, ds, 154, Vector3d(1, 2, 3), q0, sign);
      const RodLoads loads = Loads(m, ds, nodes);
      double max_load = 0;
      for (std::size_t k = 0; k < nodes.size(); ++k) {
        max_load = std::max({max_load, loads.f[k].norm(), loads.n[k].norm()});
      }
      EXPECT_LT(max_load, 1e-12);
      EXPECT_LT(ElasticEnergy(m, ds, nodes), 1e-25);
      const RodMaxStrain strain = MaxStrains(m, ds, nodes);
      EXPECT_LT(std::max({strain.shear1, strain.shear2, strain.stretch}), 1e-13);

      const double kappa = m.kappa1, tau = m.tau;
      const double r = kappa / (kappa * kappa + tau * tau);
      const double pitch = 2 * pi * std::abs(tau) / (kappa * kappa + tau * tau);
      const HelixGeometry g = MeasureHelix(nodes.X, 0, nodes.size() - 1);
      EXPECT_NEAR(g.radius, r, 1e-3 * r);
      EXPECT_NEAR(g.pitch, pitch, 1e-3 * pitch);
      EXPECT_LT(g.radius_spread, 1e-10);
      EXPECT_LT(g.pitch_spread, 1e-10);
      EXPECT_EQ(g.handedness, sign > 0 ? 1 : -1);
    }
  }
}

TEST(RodKernels, MeasureHelixOnAnalyticHelix) {
  // Exact helix points at equal angular steps: radius and pitch to round-off.
  for (const double chirality : {-1.0, 1.0}) {
    const double r = 0.37, c = 0.21, dphi = 0.13;
    std::vector<Vector3d> X;
    for (int k = 0; k < 60; ++k) {
      const double phi = chirality * k * dphi;
      X.push_back(Vector3d(r * std::cos(phi), r * std::sin(phi), c * k * dphi) +
                  Vector3d(0.5, -1, 2));
    }
    const HelixGeometry g = MeasureHelix(X, 0, X.size() - 1);
    EXPECT_NEAR(g.radius, r, 1e-12);
    EXPECT_NEAR(g.pitch, 2 * pi * c, 1e-12);
    EXPECT_EQ(g.handedness, chirality > 0 ? 1 : -1);
  }
}
