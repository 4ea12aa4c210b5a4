// Diagnostics of rotating helical rods (DESIGN.md section 8), from the centre line alone: the
// helix geometry (MeasureHelix), the helical wave, and between two rods separation and linking.
//
// Helical wave speed. On a helix, the second difference d_k = X_{k+1} - 2 X_k + X_{k-1}
// points from X_k at the helix axis, so rho_k = -r d_k/|d_k| is the offset of node k from
// the axis; the axis direction a is the mean of d_k x d_{k+1}, oriented away from the motor.
// The mean angular velocity of the nodes about the axis is
//   Omega_a = mean_k ((rho_k x V_k) . a) / |rho_k|^2,
// and the phase phi(s, t) = chi s + Omega_a t of a helix of handedness h = sign(chi) and
// |chi| = 2 pi / (arc length of one turn) travels at ds/dt = -Omega_a / chi. So the wave
// speed (um of arc length per s, positive when the wave travels away from the motor) is
//   c = -h Omega_a / |chi|.
// A rotation of the axis itself (whirling) adds to Omega_a a term that averages out over
// whole turns, so use a stretch of rod of at least one turn.
#pragma once

#include <Eigen/Dense>

#include <vector>

namespace flagella {

// Helix radius, pitch and handedness measured from the centre line X_first..X_last alone.
// For points on a helix at equal angular increments dphi, the second differences
// d_k = X_{k+1} - 2 X_k + X_{k-1} point at the axis with |d_k| = 4 r sin^2(dphi/2), the axis
// is along d_k x d_{k+1}, and the axial advance per node is (X_{k+1} - X_k).axis; the
// per-node estimates are averaged. The handedness is the sign of the discrete torsion
// ((X_{k+1}-X_k) x (X_{k+2}-X_{k+1})).(X_{k+3}-X_{k+2}) (positive = right-handed), reported
// as +1 or -1 when all nodes agree and 0 otherwise.
struct HelixGeometry {
  double radius = 0;        // mean (um)
  double pitch = 0;         // mean axial distance per turn (um), positive
  double radius_spread = 0; // max - min of the per-node radii (um)
  double pitch_spread = 0;  // max - min of the per-node pitches (um)
  int handedness = 0;
};
HelixGeometry MeasureHelix(const std::vector<Eigen::Vector3d> &X, std::size_t first,
                           std::size_t last);

struct HelicalWave {
  double speed = 0;            // c (um/s), positive away from the motor
  double angular_velocity = 0; // Omega_a (rad/s) about the axis oriented away from the motor
  double radius = 0;           // mean helix radius (um)
  double pitch = 0;            // mean axial advance per turn (um)
  int handedness = 0;          // +1 right, -1 left, 0 if the nodes disagree
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
};

// Nodes first..last (inclusive, node 0 is the motor end) with velocities V. All zero when
// the nodes are (nearly) straight and so describe no helix.
HelicalWave MeasureHelicalWave(const std::vector<Eigen::Vector3d> &X,
                               const std::vector<Eigen::Vector3d> &V, std::size_t first,
                               std::size_t last);

} // namespace flagella

namespace flagella {

// Gauss linking integral of two open polylines, (1/4 pi) sum over segment pairs of the
// signed solid angle subtended by one segment pair (exact for straight segments; Klenin &
// Langowski, Biopolymers 54, 307 (2000)). Integer for closed curves; for the two open centre
// lines of a pair of flagella it counts how often they wind around each other.
double LinkingNumber(const std::vector<Eigen::Vector3d> &a, const std::vector<Eigen::Vector3d> &b);

// Mean distance between nodes k of two rods over the distal half (k >= M/2 of the shorter).
double DistalSeparation(const std::vector<Eigen::Vector3d> &a,
                        const std::vector<Eigen::Vector3d> &b);

// Azimuth (rad) of `tip` about the line through `base` along `axis`, in the frame
// (e1, e2, axis) with e1 the projection of x-hat (or y-hat when the axis is along x).
double Azimuth(const Eigen::Vector3d &tip, const Eigen::Vector3d &base,
               const Eigen::Vector3d &axis);

} // namespace flagella
