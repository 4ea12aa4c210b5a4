// Rod parameters from the options database and the Lagrangian state Vec (layout in rod.hpp).
#include "rod/rod.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace flagella {

namespace {

const char *const HandednessTypes[] = {"left", "right", "RodHandedness", "ROD_HANDEDNESS_",
                                       nullptr};
const char *const TwistEnergyTypes[] = {"standard", "double_well", "TwistEnergy",
                                        "ROD_TWIST_ENERGY_", nullptr};
const char *const MotorLawTypes[] = {"rate", "torque", "curve", "MotorLaw", "MOTOR_LAW_", nullptr};
const char *const MotorDirectionTypes[] = {"ccw", "cw", "MotorDirection", "MOTOR_DIRECTION_",
                                           nullptr};
enum RodHandedness { ROD_HANDEDNESS_LEFT, ROD_HANDEDNESS_RIGHT };
enum MotorLaw { MOTOR_LAW_RATE, MOTOR_LAW_TORQUE, MOTOR_LAW_CURVE };
enum MotorDirection { MOTOR_DIRECTION_CCW, MOTOR_DIRECTION_CW };
// The options that only a load-dependent law reads, as bits.
enum MotorOption : unsigned { kTorque = 1, kStall = 2, kKnee = 4, kZeroLoad = 8, kDirection = 16 };
const unsigned kCurveOptions = kStall | kKnee | kZeroLoad | kDirection;
const char *MotorOptionName(unsigned bit) {
  switch (bit) {
  case kTorque:
    return "motor_torque";
  case kStall:
    return "motor_stall_torque";
  case kKnee:
    return "motor_knee_frequency";
  case kZeroLoad:
    return "motor_zero_load_frequency";
  default:
    return "motor_direction";
  }
}
// The options the law reads.
unsigned MotorOptionsOfLaw(int law) {
  return law == MOTOR_LAW_TORQUE ? kTorque : law == MOTOR_LAW_CURVE ? kCurveOptions : 0;
}
enum RodTwistEnergy { ROD_TWIST_ENERGY_STANDARD, ROD_TWIST_ENERGY_DOUBLE_WELL };

// The raw option values of one rod, in the units of the option list in rod.hpp.
struct RodOptionValues {
  PetscReal length = 6, ds = 0;
  PetscReal a1 = 3.5e-3, a2 = 3.5e-3, a3 = 3.5e-3;
  PetscReal b1 = 0.8, b2 = 0.8, b3 = 0.8;
  PetscReal kappa1 = 1.3057, kappa2 = 0, tau = 2.1475;
  PetscEnum handedness = (PetscEnum)ROD_HANDEDNESS_LEFT;
  PetscEnum twist_energy = (PetscEnum)ROD_TWIST_ENERGY_STANDARD;
  PetscReal motor_position[3] = {0, 0, 0};
  PetscReal motor_axis[3] = {0, 0, 1};
  PetscReal motor_frequency = 100;
  PetscEnum motor_law = (PetscEnum)MOTOR_LAW_RATE;
  PetscEnum motor_direction = (PetscEnum)MOTOR_DIRECTION_CCW;
  PetscReal motor_torque = 0, stall_torque = 0, knee_frequency = 0, zero_load_frequency = 0;
  unsigned motor_set = 0; // the MotorOption values given, here or for all rods
  unsigned motor_own = 0; // those given under this block's own prefix
  PetscReal hook_length = 0, hook_a1 = 0, hook_a2 = 0;
  PetscBool hook_a1_set = PETSC_FALSE, hook_a2_set = PETSC_FALSE; // unset: the filament's
};

// A 3-vector option; the count check is made after PetscOptionsEnd by CheckVector3.
struct Vector3Option {
  PetscInt n = 3;
  PetscBool set = PETSC_FALSE;
};

PetscErrorCode CheckVector3(MPI_Comm comm, const char *prefix, const char *name,
                            const Vector3Option &o) {
  PetscFunctionBeginUser;
  PetscCheck(!o.set || o.n == 3, comm, PETSC_ERR_ARG_SIZ,
             "-%s%s needs three comma-separated values x,y,z, got %" PetscInt_FMT, prefix, name,
             o.n);
  PetscFunctionReturn(0);
}

// Reads one block of rod options under `prefix`; the values already in v are the defaults.
PetscErrorCode ReadRodOptions(MPI_Comm comm, const char *prefix, const char *title,
                              RodOptionValues &v) {
  Vector3Option position_option, axis_option;
  PetscReal position[3] = {v.motor_position[0], v.motor_position[1], v.motor_position[2]};
  PetscReal axis[3] = {v.motor_axis[0], v.motor_axis[1], v.motor_axis[2]};
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, prefix, title, "Rod");
  PetscCall(PetscOptionsReal("-length", "Arc length of the straight reference rod (um)",
                             "RodSetFromOptions", v.length, &v.length, nullptr));
  PetscCall(PetscOptionsReal("-ds",
                             "Lagrangian spacing (um), default h/2; rounded so that "
                             "length/ds is an integer",
                             "RodSetFromOptions", v.ds, &v.ds, nullptr));
  PetscCall(PetscOptionsReal("-a1", "Bending modulus about D1 (g um^3/s^2)", "RodSetFromOptions",
                             v.a1, &v.a1, nullptr));
  PetscCall(PetscOptionsReal("-a2", "Bending modulus about D2 (g um^3/s^2)", "RodSetFromOptions",
                             v.a2, &v.a2, nullptr));
  PetscCall(PetscOptionsReal("-a3", "Twist modulus (g um^3/s^2)", "RodSetFromOptions", v.a3, &v.a3,
                             nullptr));
  PetscCall(PetscOptionsReal("-b1", "Shear modulus along D1 (g um/s^2)", "RodSetFromOptions", v.b1,
                             &v.b1, nullptr));
  PetscCall(PetscOptionsReal("-b2", "Shear modulus along D2 (g um/s^2)", "RodSetFromOptions", v.b2,
                             &v.b2, nullptr));
  PetscCall(PetscOptionsReal("-b3", "Stretch modulus (g um/s^2)", "RodSetFromOptions", v.b3, &v.b3,
                             nullptr));
  PetscCall(PetscOptionsReal("-kappa1", "Intrinsic curvature about D1 (1/um)", "RodSetFromOptions",
                             v.kappa1, &v.kappa1, nullptr));
  PetscCall(PetscOptionsReal("-kappa2", "Intrinsic curvature about D2 (1/um)", "RodSetFromOptions",
                             v.kappa2, &v.kappa2, nullptr));
  PetscCall(PetscOptionsReal("-tau",
                             "Magnitude of the intrinsic twist (1/um); sign from "
                             "-handedness",
                             "RodSetFromOptions", v.tau, &v.tau, nullptr));
  PetscCall(PetscOptionsEnum("-handedness", "Handedness of the rest helix (left: tau < 0)",
                             "RodSetFromOptions", HandednessTypes, v.handedness, &v.handedness,
                             nullptr));
  PetscCall(PetscOptionsEnum("-twist_energy", "Twist energy: standard or double_well (eq. 11)",
                             "RodSetFromOptions", TwistEnergyTypes, v.twist_energy, &v.twist_energy,
                             nullptr));
  PetscCall(PetscOptionsRealArray(
      "-motor_position", "Motor node position x,y,z (um), default 0,0,0", "RodSetFromOptions",
      position, &position_option.n, &position_option.set));
  PetscCall(PetscOptionsRealArray(
      "-motor_axis", "Motor axis x,y,z (D3 of the motor node; normalized), default 0,0,1",
      "RodSetFromOptions", axis, &axis_option.n, &axis_option.set));
  PetscCall(
      PetscOptionsReal("-motor_frequency",
                       "Rate law: motor rate (Hz); > 0 counterclockwise seen from the free end "
                       "(the load-dependent laws ignore it)",
                       "RodSetFromOptions", v.motor_frequency, &v.motor_frequency, nullptr));
  PetscCall(PetscOptionsEnum("-motor_law",
                             "Motor law: rate (prescribed -motor_frequency), torque (constant "
                             "-motor_torque) or curve (torque-speed curve)",
                             "RodSetFromOptions", MotorLawTypes, v.motor_law, &v.motor_law,
                             nullptr));
  PetscBool set;
  v.motor_own = 0;
  PetscCall(PetscOptionsReal("-motor_torque",
                             "Torque of the torque law (g um^2/s^2; > 0 counterclockwise seen "
                             "from the free end)",
                             "RodSetFromOptions", v.motor_torque, &v.motor_torque, &set));
  if (set) v.motor_own |= kTorque;
  PetscCall(PetscOptionsReal("-motor_stall_torque",
                             "Curve law: torque from rest up to the knee (g um^2/s^2)",
                             "RodSetFromOptions", v.stall_torque, &v.stall_torque, &set));
  if (set) v.motor_own |= kStall;
  PetscCall(PetscOptionsReal("-motor_knee_frequency",
                             "Curve law: speed (Hz) up to which the torque is the stall torque; "
                             "0 gives a straight line",
                             "RodSetFromOptions", v.knee_frequency, &v.knee_frequency, &set));
  if (set) v.motor_own |= kKnee;
  PetscCall(PetscOptionsReal(
      "-motor_zero_load_frequency", "Curve law: speed (Hz) at which the torque falls to zero",
      "RodSetFromOptions", v.zero_load_frequency, &v.zero_load_frequency, &set));
  if (set) v.motor_own |= kZeroLoad;
  PetscCall(PetscOptionsEnum(
      "-motor_direction", "Curve law: direction, ccw or cw seen from the free end",
      "RodSetFromOptions", MotorDirectionTypes, v.motor_direction, &v.motor_direction, &set));
  if (set) v.motor_own |= kDirection;
  v.motor_set |= v.motor_own;
  PetscCall(PetscOptionsReal("-hook_length",
                             "Length of the flexible hook at the motor (um), rounded to whole "
                             "segments (at least one); 0: no hook",
                             "RodSetFromOptions", v.hook_length, &v.hook_length, nullptr));
  PetscCall(PetscOptionsReal("-hook_a1",
                             "Bending modulus of the hook about D1 (g um^3/s^2), default the "
                             "rod's a1",
                             "RodSetFromOptions", v.hook_a1, &v.hook_a1, &set));
  v.hook_a1_set = (PetscBool)(v.hook_a1_set || set);
  PetscCall(PetscOptionsReal("-hook_a2",
                             "Bending modulus of the hook about D2 (g um^3/s^2), default the "
                             "rod's a2",
                             "RodSetFromOptions", v.hook_a2, &v.hook_a2, &set));
  v.hook_a2_set = (PetscBool)(v.hook_a2_set || set);
  PetscOptionsEnd();
  PetscCall(CheckVector3(comm, prefix, "motor_position", position_option));
  PetscCall(CheckVector3(comm, prefix, "motor_axis", axis_option));
  for (int d = 0; d < 3; ++d) {
    if (position_option.set) v.motor_position[d] = position[d];
    if (axis_option.set) v.motor_axis[d] = axis[d];
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CheckPositive(MPI_Comm comm, const char *prefix, const char *name, PetscReal value) {
  PetscFunctionBeginUser;
  PetscCheck(std::isfinite(value) && value > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-%s%s must be positive, got %g", prefix, name, (double)value);
  PetscFunctionReturn(0);
}

// The motor law's values of rod `prefix`: each law has what it needs and nothing it ignores
// (given for this rod), and a curve falls from its knee. A value is named with the prefix it
// was given under (this rod's, or rod_ for all rods).
PetscErrorCode ValidateMotorOptions(MPI_Comm comm, const char *prefix, const RodOptionValues &v) {
  const int law = (int)v.motor_law;
  const auto from = [&](unsigned bit) { return v.motor_own & bit ? prefix : "rod_"; };
  PetscFunctionBeginUser;
  const unsigned ignored = v.motor_own & ~MotorOptionsOfLaw(law);
  for (unsigned bit = 1; bit <= kDirection; bit <<= 1)
    PetscCheck(!(ignored & bit), comm, PETSC_ERR_ARG_WRONG,
               "-%s%s is given, but -%smotor_law is %s, which does not use it", prefix,
               MotorOptionName(bit), prefix, MotorLawTypes[law]);
  if (law == MOTOR_LAW_TORQUE) {
    PetscCheck(v.motor_set & kTorque, comm, PETSC_ERR_ARG_WRONG,
               "-%smotor_law torque needs a torque: give -%smotor_torque (g um^2/s^2)", prefix,
               prefix);
    PetscCheck(std::isfinite(v.motor_torque), comm, PETSC_ERR_ARG_OUTOFRANGE,
               "-%smotor_torque must be finite, got %g", from(kTorque), (double)v.motor_torque);
  }
  if (law != MOTOR_LAW_CURVE) PetscFunctionReturn(0);
  PetscCheck((v.motor_set & kStall) && (v.motor_set & kZeroLoad), comm, PETSC_ERR_ARG_WRONG,
             "-%smotor_law curve needs -%smotor_stall_torque (g um^2/s^2) and "
             "-%smotor_zero_load_frequency (Hz)",
             prefix, prefix, prefix);
  PetscCheck(std::isfinite(v.stall_torque) && v.stall_torque > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-%smotor_stall_torque must be positive (the direction is -%smotor_direction), got %g",
             from(kStall), prefix, (double)v.stall_torque);
  PetscCheck(std::isfinite(v.knee_frequency) && v.knee_frequency >= 0, comm,
             PETSC_ERR_ARG_OUTOFRANGE,
             "-%smotor_knee_frequency must be >= 0 (the direction is -%smotor_direction), got %g",
             from(kKnee), prefix, (double)v.knee_frequency);
  PetscCheck(std::isfinite(v.zero_load_frequency) && v.zero_load_frequency > v.knee_frequency, comm,
             PETSC_ERR_ARG_OUTOFRANGE,
             "-%smotor_zero_load_frequency must be above the knee (-%smotor_knee_frequency %g "
             "Hz), got %g",
             from(kZeroLoad), from(kKnee), (double)v.knee_frequency, (double)v.zero_load_frequency);
  PetscFunctionReturn(0);
}

// Validates one block of values read under `prefix` (the defaults have been validated with
// the prefix they were read under, so any bad value was set with this prefix). The motor law
// is checked per rod only (a law for all rods may take its values per rod).
PetscErrorCode ValidateRodOptions(MPI_Comm comm, const char *prefix, const RodOptionValues &v,
                                  bool per_rod) {
  PetscFunctionBeginUser;
  PetscCall(CheckPositive(comm, prefix, "length", v.length));
  PetscCall(CheckPositive(comm, prefix, "ds", v.ds));
  PetscCall(CheckPositive(comm, prefix, "a1", v.a1));
  PetscCall(CheckPositive(comm, prefix, "a2", v.a2));
  PetscCall(CheckPositive(comm, prefix, "a3", v.a3));
  PetscCall(CheckPositive(comm, prefix, "b1", v.b1));
  PetscCall(CheckPositive(comm, prefix, "b2", v.b2));
  PetscCall(CheckPositive(comm, prefix, "b3", v.b3));
  PetscCheck(std::isfinite(v.kappa1), comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-%skappa1 must be finite, got %g", prefix, (double)v.kappa1);
  PetscCheck(std::isfinite(v.kappa2), comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-%skappa2 must be finite, got %g", prefix, (double)v.kappa2);
  PetscCheck(std::isfinite(v.tau) && v.tau >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-%stau is the twist magnitude and must be >= 0 (the sign comes from "
             "-%shandedness), got %g",
             prefix, prefix, (double)v.tau);
  PetscCheck((int)v.twist_energy != ROD_TWIST_ENERGY_DOUBLE_WELL || v.tau > 0, comm,
             PETSC_ERR_ARG_OUTOFRANGE,
             "-%stau must be positive with -%stwist_energy double_well, got %g", prefix, prefix,
             (double)v.tau);
  const double ratio = v.length / v.ds;
  PetscCheck(std::isfinite(ratio) && std::lround(ratio) >= 2, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-%sds = %g with -%slength = %g gives %ld segments; a rod needs at least 3 nodes",
             prefix, (double)v.ds, prefix, (double)v.length,
             std::isfinite(ratio) ? std::lround(ratio) : -1L);
  const Eigen::Vector3d axis(v.motor_axis[0], v.motor_axis[1], v.motor_axis[2]);
  PetscCheck(std::isfinite(axis.norm()) && axis.norm() > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-%smotor_axis must be a nonzero vector, got %g,%g,%g", prefix, (double)axis[0],
             (double)axis[1], (double)axis[2]);
  PetscCheck(std::isfinite(v.motor_frequency), comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-%smotor_frequency must be finite, got %g", prefix, (double)v.motor_frequency);
  if (per_rod) PetscCall(ValidateMotorOptions(comm, prefix, v));
  PetscCheck(std::isfinite(v.hook_length) && v.hook_length >= 0 && v.hook_length < v.length, comm,
             PETSC_ERR_ARG_OUTOFRANGE,
             "-%shook_length must be in [0, the rod's length %g) um, got %g", prefix,
             (double)v.length, (double)v.hook_length);
  if (v.hook_a1_set) PetscCall(CheckPositive(comm, prefix, "hook_a1", v.hook_a1));
  if (v.hook_a2_set) PetscCall(CheckPositive(comm, prefix, "hook_a2", v.hook_a2));
  for (int d = 0; d < 3; ++d) {
    PetscCheck(std::isfinite(v.motor_position[d]), comm, PETSC_ERR_ARG_OUTOFRANGE,
               "-%smotor_position must be finite, got component %d = %g", prefix, d,
               (double)v.motor_position[d]);
  }
  PetscFunctionReturn(0);
}

RodParams ParamsFromValues(const RodOptionValues &v) {
  RodParams p;
  p.material.a1 = v.a1, p.material.a2 = v.a2, p.material.a3 = v.a3;
  p.material.b1 = v.b1, p.material.b2 = v.b2, p.material.b3 = v.b3;
  p.material.kappa1 = v.kappa1, p.material.kappa2 = v.kappa2;
  p.material.tau = (int)v.handedness == ROD_HANDEDNESS_LEFT ? -v.tau : v.tau;
  p.material.twist_energy = (int)v.twist_energy == ROD_TWIST_ENERGY_DOUBLE_WELL
                                ? TwistEnergy::DoubleWell
                                : TwistEnergy::Standard;
  p.length = v.length;
  p.M = static_cast<PetscInt>(std::lround(v.length / v.ds)) + 1;
  p.ds = v.length / (p.M - 1);
  p.motor_position = Eigen::Vector3d(v.motor_position[0], v.motor_position[1], v.motor_position[2]);
  const Eigen::Vector3d axis(v.motor_axis[0], v.motor_axis[1], v.motor_axis[2]);
  switch ((int)v.motor_law) {
  case MOTOR_LAW_TORQUE:
    p.motor = std::make_shared<ConstantTorqueMotor>(axis, v.motor_torque);
    break;
  case MOTOR_LAW_CURVE:
    p.motor = std::make_shared<TorqueSpeedCurveMotor>(
        axis, v.stall_torque, v.knee_frequency, v.zero_load_frequency,
        (int)v.motor_direction == MOTOR_DIRECTION_CW ? -1 : 1);
    break;
  default:
    p.motor = std::make_shared<PrescribedRateMotor>(axis, v.motor_frequency);
  }
  if (v.hook_length > 0)
    p.material.hook_segments = std::max(1, (int)std::lround(v.hook_length / p.ds));
  p.material.hook_a1 = v.hook_a1_set ? v.hook_a1 : v.a1;
  p.material.hook_a2 = v.hook_a2_set ? v.hook_a2 : v.a2;
  return p;
}

PetscErrorCode CheckWholeVec(const RodSet &rods, Vec Y) {
  PetscInt n;
  PetscFunctionBeginUser;
  PetscCall(VecGetLocalSize(Y, &n));
  PetscCheck(n == kRodNodeDof * rods.NumNodes(), PetscObjectComm((PetscObject)Y), PETSC_ERR_ARG_SIZ,
             "rod state Vec has %" PetscInt_FMT " local entries, expected %" PetscInt_FMT
             " (7 per node, %" PetscInt_FMT " nodes, whole on each rank)",
             n, kRodNodeDof * rods.NumNodes(), rods.NumNodes());
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode RodSetFromOptions(MPI_Comm comm, PetscInt K, PetscReal h, RodSet &rods) {
  PetscFunctionBeginUser;
  PetscCheck(K >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "the number of rods must be >= 0, got %" PetscInt_FMT, K);
  RodOptionValues common;
  common.ds = h / 2;
  PetscCall(ReadRodOptions(comm, "rod_", "Kirchhoff rod options (all rods)", common));
  PetscCheck(common.ds > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-rod_ds must be positive, got %g (the default is h/2, h = %g)", (double)common.ds,
             (double)h);
  PetscCall(ValidateRodOptions(comm, "rod_", common, false));
  rods.rods.clear();
  unsigned used_by_a_law = 0;
  for (PetscInt i = 0; i < K; ++i) {
    const std::string prefix = "rod" + std::to_string(i) + "_";
    const std::string title = "Kirchhoff rod " + std::to_string(i) + " options (override rod_)";
    RodOptionValues v = common;
    PetscCall(ReadRodOptions(comm, prefix.c_str(), title.c_str(), v));
    PetscCall(ValidateRodOptions(comm, prefix.c_str(), v, true));
    rods.rods.push_back(ParamsFromValues(v));
    used_by_a_law |= MotorOptionsOfLaw((int)v.motor_law);
    const RodParams &p = rods.rods.back();
    PetscCheck(p.material.hook_segments < p.M - 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
               "-%shook_length %g um is all %" PetscInt_FMT " segments of the rod; a hook is its "
               "first segments, not all of it",
               prefix.c_str(), (double)v.hook_length, p.M - 1);
  }
  const unsigned unused = common.motor_own & ~used_by_a_law;
  for (unsigned bit = 1; bit <= kDirection && K > 0; bit <<= 1)
    PetscCheck(!(unused & bit), comm, PETSC_ERR_ARG_WRONG,
               "-rod_%s is given, but no rod's -rod<i>_motor_law uses it", MotorOptionName(bit));
  RodSetFinalize(rods);
  PetscFunctionReturn(0);
}

void RodSetFinalize(RodSet &rods) {
  rods.offset.assign(1, 0);
  for (const RodParams &p : rods.rods) rods.offset.push_back(rods.offset.back() + p.M);
}

PetscErrorCode RodSetView(const RodSet &rods, PetscViewer viewer) {
  PetscFunctionBeginUser;
  for (std::size_t r = 0; r < rods.rods.size(); ++r) {
    const RodParams &p = rods.rods[r];
    const RodMaterial &m = p.material;
    PetscCall(PetscViewerASCIIPrintf(
        viewer, "rod %zu: M = %" PetscInt_FMT " nodes, length %g um, ds %.6g um\n", r, p.M,
        (double)p.length, (double)p.ds));
    PetscCall(PetscViewerASCIIPrintf(
        viewer,
        "  a = (%g, %g, %g) g um^3/s^2, b = (%g, %g, %g) g um/s^2, kappa = (%g, %g) 1/um, "
        "tau = %g 1/um (%s, %s twist)\n",
        m.a1, m.a2, m.a3, m.b1, m.b2, m.b3, m.kappa1, m.kappa2, m.tau,
        m.tau < 0 ? "left-handed" : "right-handed",
        m.twist_energy == TwistEnergy::Standard ? "standard" : "double-well"));
    const Eigen::Vector3d &axis = p.motor->Axis();
    PetscCall(PetscViewerASCIIPrintf(viewer, "  motor at (%g, %g, %g) um, axis (%g, %g, %g), %s\n",
                                     p.motor_position[0], p.motor_position[1], p.motor_position[2],
                                     axis[0], axis[1], axis[2], p.motor->Describe().c_str()));
    if (m.hook_segments > 0)
      PetscCall(PetscViewerASCIIPrintf(
          viewer, "  hook: %d segments (%g um), a1 = %g, a2 = %g g um^3/s^2\n", m.hook_segments,
          m.hook_segments * (double)p.ds, m.hook_a1, m.hook_a2));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode RodStateCreate(MPI_Comm comm, const RodSet &rods, Vec *Y) {
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  PetscCheck(size == 1, comm, PETSC_ERR_ARG_WRONG,
             "the rod state is held whole on each rank: pass a one-rank communicator "
             "(e.g. PETSC_COMM_SELF), got one of size %d",
             size);
  const PetscInt n = kRodNodeDof * rods.NumNodes();
  PetscCall(VecCreate(comm, Y));
  PetscCall(VecSetSizes(*Y, n, n));
  PetscCall(VecSetType(*Y, VECSTANDARD));
  PetscCall(PetscObjectSetName((PetscObject)*Y, "rod_state"));
  PetscFunctionReturn(0);
}

PetscErrorCode RodStateSetInitial(const RodSet &rods, PetscReal t, Vec Y) {
  PetscFunctionBeginUser;
  std::vector<RodNodes> nodes(rods.rods.size());
  for (std::size_t r = 0; r < rods.rods.size(); ++r) {
    const RodParams &p = rods.rods[r];
    const Eigen::Quaterniond q0 =
        p.motor->Prescribed() ? p.motor->Orientation(t) : p.motor->Triad(0);
    const Eigen::Vector3d axis = TriadFromQuaternion(q0).col(2);
    for (PetscInt k = 0; k < p.M; ++k) {
      nodes[r].X.push_back(p.motor_position + (k * p.ds) * axis);
      nodes[r].q.push_back(q0);
    }
  }
  PetscCall(RodStateSetNodes(rods, nodes, Y));
  PetscFunctionReturn(0);
}

PetscErrorCode RodStateGetNodes(const RodSet &rods, Vec Y, std::vector<RodNodes> &nodes) {
  const PetscScalar *y;
  PetscFunctionBeginUser;
  PetscCall(CheckWholeVec(rods, Y));
  PetscCall(VecGetArrayRead(Y, &y));
  nodes.resize(rods.rods.size());
  for (std::size_t r = 0; r < rods.rods.size(); ++r) {
    const PetscInt M = rods.rods[r].M;
    nodes[r].X.resize(M);
    nodes[r].q.resize(M);
    for (PetscInt k = 0; k < M; ++k) {
      const PetscScalar *node = y + kRodNodeDof * (rods.offset[r] + k);
      nodes[r].X[k] = Eigen::Vector3d(node[0], node[1], node[2]);
      nodes[r].q[k] = Eigen::Quaterniond(node[3], node[4], node[5], node[6]);
    }
  }
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscFunctionReturn(0);
}

PetscErrorCode RodStateSetNodes(const RodSet &rods, const std::vector<RodNodes> &nodes, Vec Y) {
  PetscScalar *y;
  PetscFunctionBeginUser;
  PetscCall(CheckWholeVec(rods, Y));
  PetscCheck(nodes.size() == rods.rods.size(), PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
             "got nodes of %zu rods, expected %zu", nodes.size(), rods.rods.size());
  PetscCall(VecGetArray(Y, &y));
  for (std::size_t r = 0; r < rods.rods.size(); ++r) {
    const PetscInt M = rods.rods[r].M;
    PetscCheck((PetscInt)nodes[r].size() == M && nodes[r].q.size() == nodes[r].X.size(),
               PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
               "rod %zu: got %zu nodes, expected %" PetscInt_FMT, r, nodes[r].size(), M);
    for (PetscInt k = 0; k < M; ++k) {
      PetscScalar *node = y + kRodNodeDof * (rods.offset[r] + k);
      const Eigen::Vector3d &X = nodes[r].X[k];
      const Eigen::Quaterniond &q = nodes[r].q[k];
      node[0] = X[0], node[1] = X[1], node[2] = X[2];
      node[3] = q.w(), node[4] = q.x(), node[5] = q.y(), node[6] = q.z();
    }
  }
  PetscCall(VecRestoreArray(Y, &y));
  PetscFunctionReturn(0);
}

PetscErrorCode RodStateNormalizeAndImposeMotors(const RodSet &rods, PetscReal t, Vec Y) {
  PetscScalar *y;
  PetscFunctionBeginUser;
  PetscCall(CheckWholeVec(rods, Y));
  PetscCall(VecGetArray(Y, &y));
  for (std::size_t r = 0; r < rods.rods.size(); ++r) {
    const RodParams &p = rods.rods[r];
    for (PetscInt k = 0; k < p.M; ++k) {
      PetscScalar *node = y + kRodNodeDof * (rods.offset[r] + k);
      Eigen::Quaterniond q(node[3], node[4], node[5], node[6]);
      Eigen::Vector3d X(node[0], node[1], node[2]);
      if (k == 0) {
        q = p.motor->NodeTriad(t, q);
        X = p.motor_position;
      }
      q.normalize();
      node[0] = X[0], node[1] = X[1], node[2] = X[2];
      node[3] = q.w(), node[4] = q.x(), node[5] = q.y(), node[6] = q.z();
    }
  }
  PetscCall(VecRestoreArray(Y, &y));
  PetscFunctionReturn(0);
}

} // namespace flagella
