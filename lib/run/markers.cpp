// Fluid tracer markers: options, seeding and their motion (markers.hpp).
#include "run/markers.hpp"

#include "ib/ib_transfer.hpp"

namespace flagella {

PetscErrorCode MarkerSeedingFromOptions(MPI_Comm comm, const std::array<double, 3> &box_length,
                                        PetscBool &enabled, MarkerSeeding &seeding) {
  // -help shows the defaults: no plane, the whole box, no re-seeding.
  PetscReal planes[64] = {0}, box[6] = {0, 0, 0, box_length[0], box_length[1], box_length[2]},
            times[64] = {0};
  PetscInt nplanes = 64, nbox = 6, ntimes = 64, per_side = seeding.per_side;
  PetscBool set_planes = PETSC_FALSE, set_box = PETSC_FALSE, set_times = PETSC_FALSE,
            set_per_side = PETSC_FALSE;
  PetscFunctionBeginUser;
  enabled = PETSC_FALSE;
  PetscOptionsBegin(comm, nullptr, "Fluid tracer markers", "Markers");
  PetscCall(PetscOptionsBool("-markers", "Advect fluid tracer markers (markers.pvd)", "Markers",
                             enabled, &enabled, nullptr));
  PetscCall(PetscOptionsRealArray("-markers_planes", "Heights z of planes of markers (um)",
                                  "Markers", planes, &nplanes, &set_planes));
  PetscCall(PetscOptionsRealArray("-markers_box", "Box of markers x0,y0,z0,x1,y1,z1 (um)",
                                  "Markers", box, &nbox, &set_box));
  PetscCall(PetscOptionsInt("-markers_per_side", "Markers per side of a plane or box", "Markers",
                            per_side, &per_side, &set_per_side));
  PetscCall(PetscOptionsRealArray("-markers_times", "Times at which markers are seeded again (s)",
                                  "Markers", times, &ntimes, &set_times));
  PetscOptionsEnd();
  PetscCheck(enabled || !(set_planes || set_box || set_per_side || set_times), comm,
             PETSC_ERR_ARG_WRONG,
             "-markers_planes, -markers_box, -markers_per_side and -markers_times need -markers");
  if (!enabled) PetscFunctionReturn(0);
  PetscCheck(per_side >= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-markers_per_side must be at least 1, got %" PetscInt_FMT, per_side);
  PetscCheck(!set_box || nbox == 6, comm, PETSC_ERR_ARG_SIZ,
             "-markers_box needs 6 values x0,y0,z0,x1,y1,z1, got %" PetscInt_FMT, nbox);
  PetscCheck(set_planes || set_box, comm, PETSC_ERR_ARG_WRONG,
             "-markers needs -markers_planes or -markers_box to seed them");
  seeding.per_side = (int)per_side;
  seeding.planes.assign(planes, planes + (set_planes ? nplanes : 0));
  for (double z : seeding.planes)
    PetscCheck(z >= 0 && z <= box_length[2], comm, PETSC_ERR_ARG_OUTOFRANGE,
               "-markers_planes: height %g is outside the box [0, %g] um", z, box_length[2]);
  seeding.box = set_box;
  if (set_box) {
    for (int d = 0; d < 6; ++d) seeding.box_corners[d] = box[d];
    for (int d = 0; d < 3; ++d)
      PetscCheck(box[d] < box[d + 3], comm, PETSC_ERR_ARG_OUTOFRANGE,
                 "-markers_box: need x0 < x1, y0 < y1, z0 < z1; got %g >= %g in direction %d",
                 box[d], box[d + 3], d);
  }
  seeding.times.assign(times, times + (set_times ? ntimes : 0));
  for (size_t i = 0; i < seeding.times.size(); ++i)
    PetscCheck(seeding.times[i] > (i ? seeding.times[i - 1] : 0.0), comm, PETSC_ERR_ARG_OUTOFRANGE,
               "-markers_times must be positive and increasing, got %g after %g", seeding.times[i],
               i ? seeding.times[i - 1] : 0.0);
  PetscFunctionReturn(0);
}

void SeedMarkers(const MarkerSeeding &seeding, const std::array<double, 3> &box_length, double time,
                 std::vector<Eigen::Vector3d> &X, std::vector<double> &seed_time) {
  const int n = seeding.per_side;
  // Cell-centred positions along [lo, hi]: lo + (i + 1/2)(hi - lo)/n.
  auto at = [n](double lo, double hi, int i) { return lo + (i + 0.5) * (hi - lo) / n; };
  for (double z : seeding.planes)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        X.emplace_back(at(0, box_length[0], i), at(0, box_length[1], j), z);
        seed_time.push_back(time);
      }
  if (seeding.box) {
    const auto &b = seeding.box_corners;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          X.emplace_back(at(b[0], b[3], i), at(b[1], b[4], j), at(b[2], b[5], k));
          seed_time.push_back(time);
        }
  }
}

PetscErrorCode Markers::Setup(MPI_Comm comm, const std::array<double, 3> &box_length) {
  PetscFunctionBeginUser;
  box_length_ = box_length;
  PetscCall(MarkerSeedingFromOptions(comm, box_length, enabled_, seeding_));
  if (enabled_) SeedMarkers(seeding_, box_length, 0, X_, seed_time_);
  PetscFunctionReturn(0);
}

PetscErrorCode Markers::Move(const Grid &grid, int m, Vec u, PetscReal t, PetscReal dt) {
  PetscFunctionBeginUser;
  PetscCall(InterpolatePoints(grid, m, Staggering::Face, u, X_, U_));
  for (size_t k = 0; k < X_.size(); ++k) X_[k] += dt * U_[k];
  while (next_seeding_ < seeding_.times.size() && t >= seeding_.times[next_seeding_]) {
    SeedMarkers(seeding_, box_length_, t, X_, seed_time_);
    ++next_seeding_;
  }
  PetscFunctionReturn(0);
}

void Markers::Restore(std::vector<Eigen::Vector3d> X, std::vector<double> seed_time,
                      size_t seedings) {
  X_ = std::move(X);
  seed_time_ = std::move(seed_time);
  next_seeding_ = seedings;
}

} // namespace flagella
