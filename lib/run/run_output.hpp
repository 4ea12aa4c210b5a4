// The files of a run in its -output_dir:
//   options.txt        the resolved options
//   status.json        how the run stands: {"status": "running" | "finished" | "stopped",
//                      "reason", "step", "time", "checkpoint", "steps_taken", "wall_time",
//                      "mean_dt", "output_dir"}; "stopped" is a run that stopped itself
//                      (unstable, a failed step, or "interrupted by SIGTERM" / SIGINT) with the
//                      checkpoint of its last stable state; a run that died says "running"
//   rods.pvd           the series of rods_<step>.vtp (ParaView), markers.pvd, fluid.pvd
//   rods.csv           step,time,rod,max_stretch,max_shear,energy,motor_torque,motor_power,
//                      helix_radius,helix_pitch,wave_speed,motor_frequency,motor_angle (one row
//                      per rod and output; motor_frequency the rate in Hz (of a load-dependent
//                      motor, its mean over the step that ends at the output), motor_angle
//                      unwrapped, rad)
//   pairs.csv          step,time,rod_a,rod_b,distal_separation,linking_number,tip_phase,
//                      motor_phase (one row per pair and output; tip_phase unwrapped from
//                      output to output; motor_phase = motor_angle of rod_a - of rod_b)
// Rank 0 writes every file but the fluid fields. A run that is not a restart first removes the
// files of these names (any step) an earlier run left in the directory; a restart from step n
// removes those of steps after n, and the series and the CSV files keep what was written up to
// step n and continue (with their headers, in a directory that has none yet). Every file is
// checked up to its close: a full disk stops the run with "no space left writing FILE" and no
// truncated file under a final name (the CSV files are cut back to their last whole output).
#pragma once

#include "ib/coupling.hpp"
#include "io/vtk_output.hpp"

#include <cstdio>
#include <string>

namespace flagella {

class RunOutput {
public:
  // Creates the directory, writes options.txt and status.json, and opens the series and CSV
  // files of `rods`; with restart, continues them from (step, t).
  PetscErrorCode Open(MPI_Comm comm, const std::string &dir, const RodSet &rods, bool restart,
                      PetscInt step, PetscReal t);
  // The rods at one output: rods_<step>.vtp and the rows of rods.csv and pairs.csv, with each
  // rod's unwrapped motor angle (rad) and motor rate (rad/s).
  PetscErrorCode WriteRods(PetscInt step, PetscReal t, const std::vector<RodNodes> &nodes,
                           const std::vector<RodLoads> &loads,
                           const std::vector<RodVelocities> &velocities,
                           const std::vector<double> &motor_angle,
                           const std::vector<double> &motor_rate);
  PetscErrorCode WriteMarkers(PetscInt step, PetscReal t, const std::vector<Eigen::Vector3d> &X,
                              const std::vector<double> &seed_time);
  // Velocity, vorticity and pressure (p may be null) at the cell centres (fluid_output.hpp).
  PetscErrorCode WriteFluid(PetscInt step, PetscReal t, const Grid &grid, Vec u, Vec p);
  // status.json (see above); checkpoint: whether checkpoint_<step>.h5 holds (step, t);
  // steps_taken and wall_time (s) of this process's time stepping, mean_dt its mean step.
  PetscErrorCode WriteStatus(const char *status, const std::string &reason, PetscInt step,
                             PetscReal t, bool checkpoint, PetscInt steps_taken = 0,
                             double wall_time = 0, double mean_dt = 0);
  // The output directory as an absolute path.
  const std::string &Directory() const { return dir_absolute_; }
  // The unwrapped tip phase of every pair, as checkpoints keep it.
  std::vector<double> &TipPhase() { return tip_phase_; }
  PetscErrorCode Close();

private:
  PetscErrorCode WriteDiagnostics(PetscInt step, PetscReal t, const std::vector<RodNodes> &nodes,
                                  const std::vector<RodLoads> &loads,
                                  const std::vector<RodVelocities> &velocities,
                                  const std::vector<double> &motor_angle,
                                  const std::vector<double> &motor_rate);
  PetscErrorCode Restore(PetscInt step, PetscReal t);
  // Removes the files of an earlier run (all, or those of steps after `after` when >= 0).
  void RemoveStale(PetscInt after);
  PetscErrorCode OpenCsv(const std::string &name, bool append, const char *header, FILE **f);

  MPI_Comm comm_ = MPI_COMM_NULL;
  PetscMPIInt rank_ = 0;
  std::string dir_, dir_absolute_;
  const RodSet *rods_ = nullptr;
  TimeSeriesIndex rods_series_{""}, markers_series_{""}, fluid_series_{""};
  FILE *rods_csv_ = nullptr, *pairs_csv_ = nullptr;
  std::vector<double> tip_phase_; // unwrapped, per pair
};

} // namespace flagella
