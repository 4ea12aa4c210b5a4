// Diagnostics of rod shapes: helix geometry, the helical wave, separation, linking number
// (diagnostics.hpp).
#include "rod/diagnostics.hpp"

#include "rod/rod_kernels.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace flagella {

HelixGeometry MeasureHelix(const std::vector<Eigen::Vector3d> &X, std::size_t first,
                           std::size_t last) {
  HelixGeometry g;
  if (last >= X.size() || last < first + 3) return g;
  const double pi = std::acos(-1.0);
  double r_min = std::numeric_limits<double>::max(), r_max = 0, r_sum = 0;
  double p_min = std::numeric_limits<double>::max(), p_max = 0, p_sum = 0;
  int count = 0;
  for (std::size_t k = first + 1; k + 1 < last; ++k) {
    const Eigen::Vector3d d_k = X[k + 1] - 2 * X[k] + X[k - 1];
    const Eigen::Vector3d d_k1 = X[k + 2] - 2 * X[k + 1] + X[k];
    const Eigen::Vector3d c = d_k.cross(d_k1);
    const double dphi = std::atan2(c.norm(), d_k.dot(d_k1));
    const double s = std::sin(0.5 * dphi);
    const double r = 0.5 * (d_k.norm() + d_k1.norm()) / (4 * s * s);
    const Eigen::Vector3d axis = c.normalized();
    const double advance = std::abs((X[k + 1] - X[k]).dot(axis));
    const double p = 2 * pi * advance / dphi;
    r_min = std::min(r_min, r), r_max = std::max(r_max, r), r_sum += r;
    p_min = std::min(p_min, p), p_max = std::max(p_max, p), p_sum += p;
    ++count;
  }
  g.radius = r_sum / count;
  g.pitch = p_sum / count;
  g.radius_spread = r_max - r_min;
  g.pitch_spread = p_max - p_min;
  int positive = 0, negative = 0;
  for (std::size_t k = first; k + 3 <= last; ++k) {
    const double torsion = (X[k + 1] - X[k]).cross(X[k + 2] - X[k + 1]).dot(X[k + 3] - X[k + 2]);
    if (torsion > 0) ++positive;
    if (torsion < 0) ++negative;
  }
  g.handedness = negative == 0 && positive > 0 ? 1 : (positive == 0 && negative > 0 ? -1 : 0);
  return g;
}

HelicalWave MeasureHelicalWave(const std::vector<Eigen::Vector3d> &X,
                               const std::vector<Eigen::Vector3d> &V, std::size_t first,
                               std::size_t last) {
  HelicalWave w;
  if (last >= X.size() || last < first + 3) return w;
  const HelixGeometry g = MeasureHelix(X, first, last);
  if (!std::isfinite(g.radius) || !std::isfinite(g.pitch)) return w; // straight: no helix
  w.radius = g.radius;
  w.pitch = g.pitch;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  double torsion = 0;
  for (std::size_t k = first + 1; k + 1 < last; ++k) {
    const Eigen::Vector3d d_k = X[k + 1] - 2 * X[k] + X[k - 1];
    const Eigen::Vector3d d_k1 = X[k + 2] - 2 * X[k + 1] + X[k];
    axis += d_k.cross(d_k1);
    torsion += (X[k] - X[k - 1]).cross(X[k + 1] - X[k]).dot(X[k + 2] - X[k + 1]);
  }
  if (axis.dot(X[last] - X[first]) < 0) axis = -axis;
  w.axis = axis.normalized();
  w.handedness = torsion > 0 ? 1 : (torsion < 0 ? -1 : 0);
  double omega = 0;
  int count = 0;
  for (std::size_t k = first + 1; k < last; ++k) {
    const Eigen::Vector3d d_k = X[k + 1] - 2 * X[k] + X[k - 1];
    if (d_k.norm() == 0) continue;
    const Eigen::Vector3d rho = -w.radius * d_k.normalized();
    omega += rho.cross(V[k]).dot(w.axis) / rho.squaredNorm();
    ++count;
  }
  w.angular_velocity = count ? omega / count : 0;
  const double pi = std::acos(-1.0);
  const double turn_length = std::hypot(2 * pi * w.radius, w.pitch);
  const double chi = turn_length > 0 ? 2 * pi / turn_length : 0;
  w.speed = chi > 0 ? -w.handedness * w.angular_velocity / chi : 0;
  return w;
}

} // namespace flagella

namespace flagella {

namespace {

double SegmentPairSolidAngle(const Eigen::Vector3d &p1, const Eigen::Vector3d &p2,
                             const Eigen::Vector3d &p3, const Eigen::Vector3d &p4) {
  const Eigen::Vector3d r13 = p3 - p1, r14 = p4 - p1, r23 = p3 - p2, r24 = p4 - p2;
  Eigen::Vector3d n[4] = {r13.cross(r14), r14.cross(r24), r24.cross(r23), r23.cross(r13)};
  for (auto &v : n) {
    const double norm = v.norm();
    if (norm == 0) return 0; // coplanar or touching segments subtend no solid angle
    v /= norm;
  }
  double omega = 0;
  for (int i = 0; i < 4; ++i) omega += std::asin(std::clamp(n[i].dot(n[(i + 1) % 4]), -1.0, 1.0));
  const double sign = (p4 - p3).cross(p2 - p1).dot(r13);
  return sign > 0 ? omega : (sign < 0 ? -omega : 0);
}

} // namespace

double LinkingNumber(const std::vector<Eigen::Vector3d> &a, const std::vector<Eigen::Vector3d> &b) {
  double sum = 0;
  for (size_t i = 0; i + 1 < a.size(); ++i)
    for (size_t j = 0; j + 1 < b.size(); ++j)
      sum += SegmentPairSolidAngle(a[i], a[i + 1], b[j], b[j + 1]);
  return sum / (4 * std::acos(-1.0));
}

double DistalSeparation(const std::vector<Eigen::Vector3d> &a,
                        const std::vector<Eigen::Vector3d> &b) {
  const size_t M = std::min(a.size(), b.size());
  double sum = 0;
  size_t count = 0;
  for (size_t k = M / 2; k < M; ++k, ++count) sum += (a[k] - b[k]).norm();
  return count ? sum / count : 0;
}

double Azimuth(const Eigen::Vector3d &tip, const Eigen::Vector3d &base,
               const Eigen::Vector3d &axis) {
  const Eigen::Vector3d a = axis.normalized();
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX() - a.x() * a;
  if (e1.norm() < 1e-6) e1 = Eigen::Vector3d::UnitY() - a.y() * a;
  e1.normalize();
  const Eigen::Vector3d e2 = a.cross(e1), r = tip - base;
  return std::atan2(r.dot(e2), r.dot(e1));
}

} // namespace flagella
