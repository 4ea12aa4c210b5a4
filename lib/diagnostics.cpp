#include "diagnostics.hpp"

#include "rod_kernels.hpp"

#include <cmath>

namespace flagella {

HelicalWave MeasureHelicalWave(const std::vector<Eigen::Vector3d> &X,
                               const std::vector<Eigen::Vector3d> &V, std::size_t first,
                               std::size_t last) {
  HelicalWave w;
  if (last >= X.size() || last < first + 3) return w;
  const HelixGeometry g = MeasureHelix(X, first, last);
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
