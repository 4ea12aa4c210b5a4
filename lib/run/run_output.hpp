// The files of a run in its -output_dir:
//   options.txt        the resolved options
//   status.json        how the run stands: {"status": "running" | "finished" | "stopped",
//                      "reason", "step", "time", "checkpoint"}; "stopped" is a run that stopped
//                      itself (unstable, or a failed step) with the checkpoint of its last
//                      stable state; a run that died says "running"
//   rods.pvd           the series of rods_<step>.vtp (ParaView), markers.pvd, fluid.pvd
//   rods.csv           step,time,rod,max_stretch,max_shear,energy,motor_torque,motor_power,
//                      helix_radius,helix_pitch,wave_speed (one row per rod and output)
//   pairs.csv          step,time,rod_a,rod_b,distal_separation,linking_number,tip_phase (one
//                      row per pair and output; tip_phase unwrapped from output to output)
// Rank 0 writes every file but the fluid fields. On a restart from step n the series and the
// CSV files keep what was written up to step n and continue.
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
  // The rods at one output: rods_<step>.vtp and the rows of rods.csv and pairs.csv.
  PetscErrorCode WriteRods(PetscInt step, PetscReal t, const std::vector<RodNodes> &nodes,
                           const std::vector<RodLoads> &loads,
                           const std::vector<RodVelocities> &velocities);
  PetscErrorCode WriteMarkers(PetscInt step, PetscReal t, const std::vector<Eigen::Vector3d> &X,
                              const std::vector<double> &seed_time);
  // Velocity, vorticity and pressure (p may be null) at the cell centres (fluid_output.hpp).
  PetscErrorCode WriteFluid(PetscInt step, PetscReal t, const Grid &grid, Vec u, Vec p);
  // status.json (see above); checkpoint: whether checkpoint_<step>.h5 holds (step, t).
  PetscErrorCode WriteStatus(const char *status, const std::string &reason, PetscInt step,
                             PetscReal t, bool checkpoint);
  // The unwrapped tip phase of every pair, as checkpoints keep it.
  std::vector<double> &TipPhase() { return tip_phase_; }
  PetscErrorCode Close();

private:
  PetscErrorCode WriteDiagnostics(PetscInt step, PetscReal t, const std::vector<RodNodes> &nodes,
                                  const std::vector<RodLoads> &loads,
                                  const std::vector<RodVelocities> &velocities);
  PetscErrorCode Restore(PetscInt step, PetscReal t);

  MPI_Comm comm_ = MPI_COMM_NULL;
  PetscMPIInt rank_ = 0;
  std::string dir_;
  const RodSet *rods_ = nullptr;
  TimeSeriesIndex rods_series_{""}, markers_series_{""}, fluid_series_{""};
  FILE *rods_csv_ = nullptr, *pairs_csv_ = nullptr;
  std::vector<double> tip_phase_; // unwrapped, per pair
};

} // namespace flagella
