// The motor laws of motor.hpp: the prescribed rate of eq. 5-8, constant torque, and the
// torque-speed curve.
#include "rod/motor.hpp"

#include <cmath>
#include <cstdio>

namespace flagella {

Motor::Motor(const Eigen::Vector3d &axis) : axis_(axis.normalized()) {
  // The minimal rotation taking z-hat onto the axis (the identity for the default axis).
  frame_ = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis_);
  frame_.normalize();
}

Eigen::Quaterniond Motor::Triad(double theta) const {
  const double half_angle = theta / 2;
  const Eigen::Quaterniond spin(std::cos(half_angle), 0, 0, std::sin(half_angle));
  return (frame_ * spin).normalized();
}

double Motor::AngleOf(const Eigen::Quaterniond &q) const {
  // In the frame (e1, e2, axis) the triad's D1 is (cos theta, sin theta, 0) when D3 = axis.
  const Eigen::Vector3d D1 = frame_.conjugate() * (q.normalized() * Eigen::Vector3d::UnitX());
  return std::atan2(D1.y(), D1.x());
}

Eigen::Quaterniond Motor::NodeTriad(double t, const Eigen::Quaterniond &q) const {
  if (Prescribed()) return Orientation(t);
  Eigen::Quaterniond p = Triad(AngleOf(q));
  if (p.coeffs().dot(q.coeffs()) < 0) p.coeffs() = -p.coeffs();
  return p;
}

PrescribedRateMotor::PrescribedRateMotor(const Eigen::Vector3d &axis, double frequency)
    : Motor(axis), frequency_(frequency) {}

ConstantTorqueMotor::ConstantTorqueMotor(const Eigen::Vector3d &axis, double torque)
    : Motor(axis), torque_(torque) {}

TorqueSpeedCurveMotor::TorqueSpeedCurveMotor(const Eigen::Vector3d &axis, double stall_torque,
                                             double knee, double zero_load, int direction)
    : Motor(axis), stall_(stall_torque), wk_(2 * std::acos(-1.0) * knee),
      w0_(2 * std::acos(-1.0) * zero_load), direction_(direction) {}

double TorqueSpeedCurveMotor::Torque(double omega) const {
  const double w = direction_ * omega;
  const double C = w <= wk_ ? stall_ : stall_ * (w0_ - w) / (w0_ - wk_);
  return direction_ * C;
}

double TorqueSpeedCurveMotor::SolveRate(double rhs, double zeta) const {
  // In the motor's direction: zeta w - C(w) = g. On the plateau C = stall; past the knee
  // C = stall - sigma (w - wk). The left side increases with w, so the first piece that holds
  // its own root is the root.
  const double g = direction_ * rhs;
  double w = (g + stall_) / zeta;
  if (w > wk_) {
    const double sigma = stall_ / (w0_ - wk_);
    w = (g + stall_ + sigma * wk_) / (zeta + sigma);
  }
  return direction_ * w;
}

std::string PrescribedRateMotor::Describe() const {
  char s[96];
  std::snprintf(s, sizeof s, "rate law: %g Hz", frequency_);
  return s;
}

std::string ConstantTorqueMotor::Describe() const {
  char s[96];
  std::snprintf(s, sizeof s, "torque law: %g g um^2/s^2", torque_);
  return s;
}

std::string TorqueSpeedCurveMotor::Describe() const {
  const double two_pi = 2 * std::acos(-1.0);
  char s[160];
  std::snprintf(s, sizeof s,
                "curve law (%s): stall torque %g g um^2/s^2 up to %g Hz, zero at %g Hz",
                direction_ > 0 ? "ccw" : "cw", stall_, wk_ / two_pi, w0_ / two_pi);
  return s;
}

} // namespace flagella
