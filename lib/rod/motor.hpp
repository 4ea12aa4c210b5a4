// Motor laws for the base (node 0) of a rod (Lim & Peskin 2012, eq. 5-8, and load-dependent
// laws beyond the paper).
//
// The motor node is held at X0 and turns about a fixed axis by the motor angle theta:
//   D3 = axis,  D1 = cos(theta) e1 + sin(theta) e2,  D2 = D3 x D1,                 (eq. 6-8)
// where (e1, e2, axis) is a right-handed frame (e1 = x-hat, e2 = y-hat for axis = z-hat, so
// the default reproduces eq. 6-8 exactly). theta > 0 turns counterclockwise for an observer
// at the free end looking back at the motor; the rate omega = dtheta/dt (rad/s).
//
// A law either prescribes the rate (the paper's motor: theta = omega t) or gives the motor's
// torque T(omega) on the rod about the axis (g um^2/s^2), which must not increase with omega.
// A load-dependent motor node turns by the rotational slip law of eq. 23 against the rod's
// next node (the fluid at the motor, inside the cell body, is not resolved):
//   omega = omega_1 + (T(omega) - tau_L) / (beta ds)
// where tau_L is the torque that the rod takes from the motor node (-n_0 . axis, the
// motor_torque of rods.csv) and omega_1 the rate of node 1 about the axis. This has one root
// since T does not increase; at a steady rotation omega = omega_1 and T(omega) = tau_L.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <string>

namespace flagella {

class Motor {
public:
  // axis need not be normalized (it must be nonzero).
  explicit Motor(const Eigen::Vector3d &axis);
  virtual ~Motor() = default;
  const Eigen::Vector3d &Axis() const { return axis_; }
  // Unit quaternion of the motor triad at angle theta (rad).
  Eigen::Quaterniond Triad(double theta) const;
  // The angle in (-pi, pi] of the triad q about the axis (q's D1 projected on (e1, e2)).
  double AngleOf(const Eigen::Quaterniond &q) const;

  // Whether the law prescribes the rate; then the angle at time t is Rate() t.
  virtual bool Prescribed() const = 0;
  // The prescribed rate (rad/s); for a load-dependent law, its rate at zero load (0: none).
  virtual double Rate() const = 0;
  // The motor's torque on the rod at rate omega (g um^2/s^2), not increasing in omega (load-
  // dependent laws only).
  virtual double Torque(double omega) const = 0;
  // The root omega of zeta omega - Torque(omega) = rhs, zeta > 0 (load-dependent laws only).
  virtual double SolveRate(double rhs, double zeta) const = 0;
  // The law and its values, in words.
  virtual std::string Describe() const = 0;

  // The rate of a load-dependent motor node (see above): load = tau_L, omega_1 the rate of the
  // rod's next node about the axis, zeta = beta ds the node's rotational slip drag.
  double NodeRate(double load, double omega_1, double zeta) const {
    return SolveRate(zeta * omega_1 - load, zeta);
  }
  // The motor node's triad at time t: the prescribed one, or q's angle about the axis (q's
  // part off the axis is dropped; the sign of q is kept, as a time integrator carries it).
  Eigen::Quaterniond NodeTriad(double t, const Eigen::Quaterniond &q) const;

  // The prescribed law's triad and angular velocity at time t.
  Eigen::Quaterniond Orientation(double t) const { return Triad(Rate() * t); }
  Eigen::Vector3d AngularVelocity(double) const { return Rate() * axis_; }

private:
  Eigen::Vector3d axis_;
  Eigen::Quaterniond frame_; // rotates (x, y, z) onto (e1, e2, axis)
};

// The paper's motor: constant rate about a fixed axis.
class PrescribedRateMotor final : public Motor {
public:
  // frequency in Hz, signed (> 0 counterclockwise).
  PrescribedRateMotor(const Eigen::Vector3d &axis, double frequency);
  bool Prescribed() const override { return true; }
  double Rate() const override { return 2 * std::acos(-1.0) * frequency_; }
  double Torque(double) const override { return 0; }
  double SolveRate(double, double) const override { return Rate(); }
  std::string Describe() const override;
  double frequency() const { return frequency_; }

private:
  double frequency_;
};

// A motor of constant torque (g um^2/s^2, signed as the rate).
class ConstantTorqueMotor final : public Motor {
public:
  ConstantTorqueMotor(const Eigen::Vector3d &axis, double torque);
  bool Prescribed() const override { return false; }
  double Rate() const override { return 0; }
  double Torque(double) const override { return torque_; }
  double SolveRate(double rhs, double zeta) const override { return (rhs + torque_) / zeta; }
  std::string Describe() const override;

private:
  double torque_;
};

// The bacterial motor's torque-speed curve, for the speed w = direction * omega in the motor's
// own direction (direction +1: counterclockwise, -1: clockwise): the torque is the stall
// torque up to the knee, then falls linearly to zero at the zero-load speed (and beyond it,
// with the same slope, below zero: the rod drives the motor); turned backwards (w < 0) the
// motor keeps its stall torque. A knee of 0 gives a straight line. Speeds in Hz here.
class TorqueSpeedCurveMotor final : public Motor {
public:
  // stall_torque > 0 (g um^2/s^2), 0 <= knee < zero_load (Hz), direction +1 or -1.
  TorqueSpeedCurveMotor(const Eigen::Vector3d &axis, double stall_torque, double knee,
                        double zero_load, int direction);
  bool Prescribed() const override { return false; }
  double Rate() const override { return direction_ * w0_; }
  double Torque(double omega) const override;
  double SolveRate(double rhs, double zeta) const override;
  std::string Describe() const override;

private:
  double stall_, wk_, w0_; // g um^2/s^2, rad/s, rad/s
  int direction_;
};

} // namespace flagella
