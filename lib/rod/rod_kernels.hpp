// Kirchhoff rod kernels: strains, transmitted force and moment, nodal loads, energy.
// Plain C++/Eigen, no PETSc (Lim & Peskin, Phys. Rev. E 85, 036307 (2012); DESIGN.md section 4).
//
// Continuum model. Centre line X(s), orthonormal triad D1, D2, D3 (material frame):
//   E = 1/2 int [ a1 (D2'.D3 - kappa1)^2 + a2 (D3'.D1 - kappa2)^2 + a3 (D1'.D2 - tau)^2
//               + b1 (D1.X')^2 + b2 (D2.X')^2 + b3 (D3.X' - 1)^2 ] ds            (eq. 9)
//   double-well twist: a3 (|D1'.D2| - tau)^2 with tau > 0                          (eq. 11)
//   F = F1 D1 + F2 D2 + F3 D3,  N = N1 D1 + N2 D2 + N3 D3                           (eq. 16-17)
//   N1 = a1 (D2'.D3 - kappa1), N2 = a2 (D3'.D1 - kappa2), N3 = a3 (D1'.D2 - tau)     (eq. 18)
//   F1 = b1 D1.X', F2 = b2 D2.X', F3 = b3 (D3.X' - 1)                               (eq. 19)
//   0 = f + dF/ds,  0 = n + dN/ds + X' x F                                          (eq. 14-15)
// where -f ds, -n ds are the force and torque applied by the arc ds to the fluid.
// The rest shape (F = N = 0) is the helix of eq. 10: radius kappa/(kappa^2+tau^2), pitch
// 2 pi |tau|/(kappa^2+tau^2), right-handed for tau > 0, left-handed for tau < 0.
//
// Discretization. Nodes k = 0..M-1 at s_k = k ds. At the half point k+1/2:
//   A = sum_i D_i^{k+1} (D_i^k)^T,  D_i^{k+1/2} = sqrt(A) D_i^k   (slerp midpoint of q_k, q_{k+1})
//   X' = (X_{k+1} - X_k)/ds,  D_i' = (D_i^{k+1} - D_i^k)/ds, dotted with D_i^{k+1/2};
//   F_{k+1/2}, N_{k+1/2} from eq. 16-19 with these strains.
// Loads applied by the rod to the fluid at node k (F, N = 0 beyond the ends):
//   f_k = F_{k+1/2} - F_{k-1/2}                                 (~ -f ds of eq. 14)
//   n_k = N_{k+1/2} - N_{k-1/2}
//       + 1/2 [(X_{k+1} - X_k) x F_{k+1/2} + (X_k - X_{k-1}) x F_{k-1/2}]   (~ -n ds of eq. 15)
// so that sum_k f_k = 0 and sum_k (X_k x f_k + n_k) = 0 exactly.
// Discrete energy: E = sum_{k+1/2} ds 1/2 [the eq. 9 integrand with the half-point strains].
//
// Flexible hook. The first hook_segments half points (k + 1/2 < hook_segments) are a hook:
// straight and untwisted at rest (kappa1 = kappa2 = tau = 0, standard twist energy), bending
// with the hook's moduli hook_a1, hook_a2 and twisting and stretching with the filament's.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <vector>

namespace flagella {

enum class TwistEnergy { Standard, DoubleWell };

// Material of one rod (units: um, s, g). tau is signed: its sign is the handedness
// (negative = left-handed). The double-well energy uses |tau| as the well position and
// breaks the tie at D1'.D2 = 0 (where eq. 11 has a cusp) towards the sign of tau.
struct RodMaterial {
  double a1 = 3.5e-3, a2 = 3.5e-3, a3 = 3.5e-3; // bending, twist moduli (g um^3/s^2)
  double b1 = 0.8, b2 = 0.8, b3 = 0.8;          // shear, stretch moduli (g um/s^2)
  double kappa1 = 1.3057, kappa2 = 0;           // intrinsic curvatures (1/um)
  double tau = -2.1475;                         // intrinsic twist (1/um)
  TwistEnergy twist_energy = TwistEnergy::Standard;
  int hook_segments = 0;                     // the first segments are a hook (see above)
  double hook_a1 = 3.5e-3, hook_a2 = 3.5e-3; // the hook's bending moduli (g um^3/s^2)
};

// The material of the half point k + 1/2: the hook's for k < hook_segments, else the rod's.
RodMaterial SegmentMaterial(const RodMaterial &material, std::size_t k);

// Positions and unit quaternions of the M nodes of one rod. The rotation matrix of q_k has
// the columns D1, D2, D3 of triad k.
struct RodNodes {
  std::vector<Eigen::Vector3d> X;
  std::vector<Eigen::Quaterniond> q;
  std::size_t size() const { return X.size(); }
};

// Point forces and torques, one per node.
struct RodLoads {
  std::vector<Eigen::Vector3d> f;
  std::vector<Eigen::Vector3d> n;
  void Resize(std::size_t M);
  void SetZero();
};

// Columns D1, D2, D3 of the rotation of q (q need not be normalized).
Eigen::Matrix3d TriadFromQuaternion(const Eigen::Quaterniond &q);
// Unit quaternion with non-negative w whose rotation has columns D1, D2, D3 (D orthonormal).
Eigen::Quaterniond QuaternionFromTriad(const Eigen::Matrix3d &D);
// Midpoint of the rotation from q_k to q_k1: sqrt(A) applied to triad k, i.e. the slerp
// midpoint along the shorter arc (the sign of q_k1 is irrelevant).
Eigen::Quaterniond MidpointQuaternion(const Eigen::Quaterniond &q_k,
                                      const Eigen::Quaterniond &q_k1);
// Time derivative of q for the world-frame angular velocity omega: q' = 1/2 (0, omega) q.
Eigen::Vector4d QuaternionRate(const Eigen::Vector3d &omega, const Eigen::Quaterniond &q);

// Everything known at one half point k+1/2.
struct HalfPoint {
  Eigen::Matrix3d D_half;  // midpoint triad, columns D1, D2, D3
  Eigen::Vector3d X_prime; // (X_{k+1} - X_k)/ds
  Eigen::Vector3d Omega;   // (D2'.D3, D3'.D1, D1'.D2) (1/um)
  Eigen::Vector3d strain;  // (D1.X', D2.X', D3.X' - 1)
  Eigen::Vector3d F_comp;  // (F1, F2, F3) (g um/s^2)
  Eigen::Vector3d N_comp;  // (N1, N2, N3) (g um^2/s^2)
  Eigen::Vector3d F_half;  // sum F_i D_i
  Eigen::Vector3d N_half;  // sum N_i D_i
};

HalfPoint ComputeHalfPoint(const RodMaterial &material, double ds, const Eigen::Vector3d &X_k,
                           const Eigen::Vector3d &X_k1, const Eigen::Quaterniond &q_k,
                           const Eigen::Quaterniond &q_k1);

// N3 as a function of the twist strain w = D1'.D2 (standard or double-well, eq. 18 / 11).
double TwistMoment(const RodMaterial &material, double w);

// The elastic load law: adds the nodal loads f_k, n_k that the rod applies to the fluid to
// `loads` (which must have the size of `nodes`), so that several load laws can accumulate.
void AddElasticLoads(const RodMaterial &material, double ds, const RodNodes &nodes,
                     RodLoads &loads);

// Discrete elastic energy (g um^2/s^2).
double ElasticEnergy(const RodMaterial &material, double ds, const RodNodes &nodes);

// Largest strains over the half points (dimensionless), as monitored by the paper.
struct RodMaxStrain {
  double shear1 = 0;  // max |D1.X'|
  double shear2 = 0;  // max |D2.X'|
  double stretch = 0; // max |D3.X' - 1|
};
RodMaxStrain MaxStrains(const RodMaterial &material, double ds, const RodNodes &nodes);

// The exact stress-free discrete rod of M nodes starting at (X0, q0): every half point has
// zero shear and stretch and Omega = (kappa1, kappa2, w) with w = tau, or for the double well
// w = twist_sign |tau|. Consecutive triads differ by the body-frame rotation of angle
// theta = 2 asin(|Omega| ds/2) about Omega/|Omega| (the finite-difference strains measure
// 2 sin(theta/2)/ds) and X_{k+1} = X_k + ds D3^{k+1/2}. Its nodes lie on a helix whose radius
// and pitch differ from eq. 10 by O(ds^2).
RodNodes DiscreteRestRod(const RodMaterial &material, double ds, std::size_t M,
                         const Eigen::Vector3d &X0, const Eigen::Quaterniond &q0,
                         double twist_sign = 1.0);

} // namespace flagella
