// Motor laws for the base (node 0) of a rod (Lim & Peskin 2012, eq. 5-8).
//
// The motor node is held at X0 and its triad is prescribed:
//   D3(t) = axis,  D1(t) = cos(omega t) e1 + sin(omega t) e2,  D2 = D3 x D1,      (eq. 6-8)
// where (e1, e2, axis) is a right-handed frame (e1 = x-hat, e2 = y-hat for axis = z-hat, so
// the default reproduces eq. 6-8 exactly) and omega = 2 pi frequency. omega > 0 turns
// counterclockwise for an observer at the free end looking back at the motor.
// A Motor is a small replaceable law: a load-dependent motor implements the same interface.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>

namespace flagella {

class Motor {
public:
  virtual ~Motor() = default;
  // Unit quaternion of the motor triad at time t (s).
  virtual Eigen::Quaterniond Orientation(double t) const = 0;
  // World-frame angular velocity of the motor triad at time t (rad/s).
  virtual Eigen::Vector3d AngularVelocity(double t) const = 0;
};

// The paper's motor: constant rate about a fixed axis.
class PrescribedRateMotor final : public Motor {
public:
  // axis need not be normalized (it must be nonzero); frequency in Hz, signed.
  PrescribedRateMotor(const Eigen::Vector3d &axis, double frequency);
  Eigen::Quaterniond Orientation(double t) const override;
  Eigen::Vector3d AngularVelocity(double t) const override;
  const Eigen::Vector3d &axis() const { return axis_; }
  double frequency() const { return frequency_; }

private:
  Eigen::Vector3d axis_;
  double frequency_;
  Eigen::Quaterniond frame_; // rotates (x, y, z) onto (e1, e2, axis)
};

} // namespace flagella
