// The prescribed-rate motor of eq. 5-8 (see motor.hpp).
#include "rod/motor.hpp"

#include <cmath>

namespace flagella {

PrescribedRateMotor::PrescribedRateMotor(const Eigen::Vector3d &axis, double frequency)
    : axis_(axis.normalized()), frequency_(frequency) {
  // The minimal rotation taking z-hat onto the axis (the identity for the default axis).
  frame_ = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis_);
  frame_.normalize();
}

Eigen::Quaterniond PrescribedRateMotor::Orientation(double t) const {
  const double half_angle = std::acos(-1.0) * frequency_ * t; // omega t / 2
  const Eigen::Quaterniond spin(std::cos(half_angle), 0, 0, std::sin(half_angle));
  return (frame_ * spin).normalized();
}

Eigen::Vector3d PrescribedRateMotor::AngularVelocity(double) const {
  return 2 * std::acos(-1.0) * frequency_ * axis_;
}

} // namespace flagella
