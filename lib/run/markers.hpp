// Fluid tracer markers, like the red particles of the paper's Fig. 1-2: points seeded in
// horizontal planes or in a box, moved with the fluid velocity interpolated at them by the
// IB kernel (dX/dt = sum_faces u delta_c(x - X) h^3, forward Euler over each step).
//
// Options (listed in -help for every scene; the others are used only with -markers):
//   -markers                      enable markers
//   -markers_planes z1,z2,...     heights (um) of horizontal planes of markers
//   -markers_box x0,y0,z0,x1,y1,z1 a box of markers (um)
//   -markers_per_side n           markers per side of each plane or box (default 12)
//   -markers_times t1,t2,...      times (s) at which the planes and the box are seeded again
//                                 (they are always seeded at t = 0)
#pragma once

#include "grid/grid.hpp"

#include <Eigen/Dense>
#include <petscsys.h>

#include <array>
#include <vector>

namespace flagella {

struct MarkerSeeding {
  std::vector<double> planes; // z of each plane (um)
  bool box = false;
  std::array<double, 6> box_corners{}; // x0, y0, z0, x1, y1, z1 (um)
  int per_side = 12;
  std::vector<double> times; // re-seeding times after 0 (s), increasing
};

// Reads the options above; `enabled` tells whether -markers was given. The box edge length
// (um, per direction) bounds the seeding planes.
PetscErrorCode MarkerSeedingFromOptions(MPI_Comm comm, const std::array<double, 3> &box_length,
                                        PetscBool &enabled, MarkerSeeding &seeding);

// Appends one seeding (every plane and the box) to X, and its time to seed_time.
void SeedMarkers(const MarkerSeeding &seeding, const std::array<double, 3> &box_length, double time,
                 std::vector<Eigen::Vector3d> &X, std::vector<double> &seed_time);

// The markers of a run: their positions, seeding times, and the seedings done.
class Markers {
public:
  // Reads the options and seeds at t = 0 when enabled; box_length as for MarkerSeedingFromOptions.
  PetscErrorCode Setup(MPI_Comm comm, const std::array<double, 3> &box_length);
  bool Enabled() const { return enabled_; }
  // Moves the markers over the step [t - dt, t] by forward Euler with the face velocity u
  // interpolated by the kernel of width m, then seeds those due by t.
  PetscErrorCode Move(const Grid &grid, int m, Vec u, PetscReal t, PetscReal dt);
  const std::vector<Eigen::Vector3d> &Positions() const { return X_; }
  const std::vector<double> &SeedTimes() const { return seed_time_; }
  size_t Seedings() const { return next_seeding_; }
  // The markers of a checkpoint: positions, seeding times, and the number of seedings done.
  void Restore(std::vector<Eigen::Vector3d> X, std::vector<double> seed_time, size_t seedings);

private:
  PetscBool enabled_ = PETSC_FALSE;
  MarkerSeeding seeding_;
  std::array<double, 3> box_length_{};
  std::vector<Eigen::Vector3d> X_, U_;
  std::vector<double> seed_time_;
  size_t next_seeding_ = 0; // index into seeding_.times
};

} // namespace flagella
