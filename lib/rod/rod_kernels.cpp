// Kirchhoff rod kernels; the equations and their discretization are stated in rod_kernels.hpp
// (Lim & Peskin 2012, eq. 9-11, 14-19; DESIGN.md section 4).
#include "rod/rod_kernels.hpp"

#include <algorithm>
#include <cmath>

namespace flagella {

void RodLoads::Resize(std::size_t M) {
  f.resize(M);
  n.resize(M);
}

void RodLoads::SetZero() {
  std::fill(f.begin(), f.end(), Eigen::Vector3d::Zero());
  std::fill(n.begin(), n.end(), Eigen::Vector3d::Zero());
}

Eigen::Matrix3d TriadFromQuaternion(const Eigen::Quaterniond &q) {
  return q.normalized().toRotationMatrix();
}

Eigen::Quaterniond QuaternionFromTriad(const Eigen::Matrix3d &D) {
  Eigen::Quaterniond q(D);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

Eigen::Quaterniond MidpointQuaternion(const Eigen::Quaterniond &q_k,
                                      const Eigen::Quaterniond &q_k1) {
  // With r = q_k1 q_k^{-1} the rotation A, sqrt(r) = (1 + r)/|1 + r| on the short arc
  // (r.w >= 0), so sqrt(r) q_k = (q_k + q_k1)/|q_k + q_k1| after aligning the sign of q_k1.
  const Eigen::Quaterniond a = q_k.normalized();
  const Eigen::Quaterniond b = q_k1.normalized();
  const double sign = a.coeffs().dot(b.coeffs()) < 0 ? -1.0 : 1.0;
  Eigen::Quaterniond mid;
  mid.coeffs() = a.coeffs() + sign * b.coeffs();
  mid.normalize();
  return mid;
}

Eigen::Vector4d QuaternionRate(const Eigen::Vector3d &omega, const Eigen::Quaterniond &q) {
  const Eigen::Vector3d v = q.vec();
  const Eigen::Vector3d dv = 0.5 * (q.w() * omega + omega.cross(v));
  return Eigen::Vector4d(-0.5 * omega.dot(v), dv.x(), dv.y(), dv.z());
}

RodMaterial SegmentMaterial(const RodMaterial &material, std::size_t k) {
  if ((int)k >= material.hook_segments) return material;
  RodMaterial hook = material;
  hook.a1 = material.hook_a1, hook.a2 = material.hook_a2;
  hook.kappa1 = hook.kappa2 = hook.tau = 0;
  hook.twist_energy = TwistEnergy::Standard;
  hook.hook_segments = 0;
  return hook;
}

double TwistMoment(const RodMaterial &material, double w) {
  if (material.twist_energy == TwistEnergy::Standard) return material.a3 * (w - material.tau);
  const double tau_abs = std::abs(material.tau);
  const double sign = w > 0 ? 1.0 : (w < 0 ? -1.0 : (material.tau < 0 ? -1.0 : 1.0));
  return material.a3 * (std::abs(w) - tau_abs) * sign;
}

HalfPoint ComputeHalfPoint(const RodMaterial &material, double ds, const Eigen::Vector3d &X_k,
                           const Eigen::Vector3d &X_k1, const Eigen::Quaterniond &q_k,
                           const Eigen::Quaterniond &q_k1) {
  HalfPoint hp;
  const Eigen::Matrix3d D_k = TriadFromQuaternion(q_k);
  const Eigen::Matrix3d D_k1 = TriadFromQuaternion(q_k1);
  hp.D_half = TriadFromQuaternion(MidpointQuaternion(q_k, q_k1));
  const Eigen::Matrix3d D_prime = (D_k1 - D_k) / ds;
  hp.X_prime = (X_k1 - X_k) / ds;

  const auto D1 = hp.D_half.col(0), D2 = hp.D_half.col(1), D3 = hp.D_half.col(2);
  hp.Omega =
      Eigen::Vector3d(D_prime.col(1).dot(D3), D_prime.col(2).dot(D1), D_prime.col(0).dot(D2));
  hp.strain = Eigen::Vector3d(D1.dot(hp.X_prime), D2.dot(hp.X_prime), D3.dot(hp.X_prime) - 1);

  hp.F_comp = Eigen::Vector3d(material.b1 * hp.strain[0], material.b2 * hp.strain[1],
                              material.b3 * hp.strain[2]);
  hp.N_comp = Eigen::Vector3d(material.a1 * (hp.Omega[0] - material.kappa1),
                              material.a2 * (hp.Omega[1] - material.kappa2),
                              TwistMoment(material, hp.Omega[2]));
  hp.F_half = hp.D_half * hp.F_comp;
  hp.N_half = hp.D_half * hp.N_comp;
  return hp;
}

void AddElasticLoads(const RodMaterial &material, double ds, const RodNodes &nodes,
                     RodLoads &loads) {
  const std::size_t M = nodes.size();
  for (std::size_t k = 0; k + 1 < M; ++k) {
    const HalfPoint hp = ComputeHalfPoint(SegmentMaterial(material, k), ds, nodes.X[k],
                                          nodes.X[k + 1], nodes.q[k], nodes.q[k + 1]);
    // Half point k+1/2 is the "+" half point of node k and the "-" half point of node k+1.
    const Eigen::Vector3d torque_arm = 0.5 * (nodes.X[k + 1] - nodes.X[k]).cross(hp.F_half);
    loads.f[k] += hp.F_half;
    loads.f[k + 1] -= hp.F_half;
    loads.n[k] += hp.N_half + torque_arm;
    loads.n[k + 1] += -hp.N_half + torque_arm;
  }
}

double ElasticEnergy(const RodMaterial &material, double ds, const RodNodes &nodes) {
  double E = 0;
  for (std::size_t k = 0; k + 1 < nodes.size(); ++k) {
    const RodMaterial m = SegmentMaterial(material, k);
    const HalfPoint hp =
        ComputeHalfPoint(m, ds, nodes.X[k], nodes.X[k + 1], nodes.q[k], nodes.q[k + 1]);
    const double twist = m.twist_energy == TwistEnergy::Standard
                             ? hp.Omega[2] - m.tau
                             : std::abs(hp.Omega[2]) - std::abs(m.tau);
    const double bend1 = hp.Omega[0] - m.kappa1, bend2 = hp.Omega[1] - m.kappa2;
    E += 0.5 * ds *
         (m.a1 * bend1 * bend1 + m.a2 * bend2 * bend2 + m.a3 * twist * twist +
          m.b1 * hp.strain[0] * hp.strain[0] + m.b2 * hp.strain[1] * hp.strain[1] +
          m.b3 * hp.strain[2] * hp.strain[2]);
  }
  return E;
}

RodMaxStrain MaxStrains(const RodMaterial &material, double ds, const RodNodes &nodes) {
  RodMaxStrain m;
  for (std::size_t k = 0; k + 1 < nodes.size(); ++k) {
    const HalfPoint hp =
        ComputeHalfPoint(material, ds, nodes.X[k], nodes.X[k + 1], nodes.q[k], nodes.q[k + 1]);
    m.shear1 = std::max(m.shear1, std::abs(hp.strain[0]));
    m.shear2 = std::max(m.shear2, std::abs(hp.strain[1]));
    m.stretch = std::max(m.stretch, std::abs(hp.strain[2]));
  }
  return m;
}

RodNodes DiscreteRestRod(const RodMaterial &material, double ds, std::size_t M,
                         const Eigen::Vector3d &X0, const Eigen::Quaterniond &q0,
                         double twist_sign) {
  // The body-frame rotation from triad k to triad k+1 of a stress-free half point.
  const auto rest_step = [&](const RodMaterial &m) {
    const double w = m.twist_energy == TwistEnergy::Standard
                         ? m.tau
                         : (twist_sign < 0 ? -1.0 : 1.0) * std::abs(m.tau);
    const Eigen::Vector3d Omega(m.kappa1, m.kappa2, w);
    const double theta = 2 * std::asin(0.5 * Omega.norm() * ds);
    return theta > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(theta, Omega.normalized()))
                     : Eigen::Quaterniond::Identity();
  };
  const Eigen::Quaterniond step = rest_step(material),
                           hook_step = rest_step(SegmentMaterial(material, 0));
  RodNodes nodes;
  nodes.X.resize(M);
  nodes.q.resize(M);
  nodes.X[0] = X0;
  nodes.q[0] = q0.normalized();
  for (std::size_t k = 0; k + 1 < M; ++k) {
    nodes.q[k + 1] =
        (nodes.q[k] * ((int)k < material.hook_segments ? hook_step : step)).normalized();
    const Eigen::Matrix3d D_half =
        TriadFromQuaternion(MidpointQuaternion(nodes.q[k], nodes.q[k + 1]));
    nodes.X[k + 1] = nodes.X[k] + ds * D_half.col(2);
  }
  return nodes;
}

} // namespace flagella
