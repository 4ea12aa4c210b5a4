// Fluid tracer markers, like the red particles of the paper's Fig. 1-2: points seeded in
// horizontal planes or in a box, moved with the fluid velocity interpolated at them by the
// IB kernel (dX/dt = sum_faces u delta_c(x - X) h^3, forward Euler over each step).
//
// Options (read only with -markers):
//   -markers                      enable markers
//   -markers_planes z1,z2,...     heights (um) of horizontal planes of markers
//   -markers_box x0,y0,z0,x1,y1,z1 a box of markers (um)
//   -markers_per_side n           markers per side of each plane or box (default 12)
//   -markers_times t1,t2,...      times (s) at which the planes and the box are seeded again
//                                 (they are always seeded at t = 0)
#pragma once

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

} // namespace flagella
