// Checkpoint files (the layout is in checkpoint.hpp).
#include "io/checkpoint.hpp"

#include "io/write_file.hpp"

#include <hdf5.h>
#include <petscviewerhdf5.h>
#include <sys/stat.h>
#include <sys/statvfs.h>

#include <cerrno>
#include <cstdio>
#include <fstream>

namespace flagella {

namespace {

// A Vec on `comm` with all `n` entries on rank 0 (filled from `data` there), so that a
// sequential array can go through the parallel HDF5 viewer.
PetscErrorCode CreateRootVec(MPI_Comm comm, const char *name, PetscInt n, Vec *v) {
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCall(VecCreateMPI(comm, rank == 0 ? n : 0, PETSC_DETERMINE, v));
  PetscCall(PetscObjectSetName((PetscObject)*v, name));
  PetscFunctionReturn(0);
}

PetscErrorCode WriteRootArray(PetscViewer viewer, MPI_Comm comm, const char *name,
                              const PetscScalar *data, PetscInt n) {
  Vec v;
  PetscScalar *a;
  PetscFunctionBeginUser;
  PetscCall(CreateRootVec(comm, name, n, &v));
  PetscCall(VecGetArray(v, &a));
  PetscInt local;
  PetscCall(VecGetLocalSize(v, &local));
  for (PetscInt i = 0; i < local; ++i) a[i] = data[i];
  PetscCall(VecRestoreArray(v, &a));
  PetscCall(VecView(v, viewer));
  PetscCall(VecDestroy(&v));
  PetscFunctionReturn(0);
}

// Reads a dataset written by WriteRootArray into `data` (size n) on every rank.
PetscErrorCode ReadRootArray(PetscViewer viewer, MPI_Comm comm, const char *name, PetscScalar *data,
                             PetscInt n) {
  Vec v;
  const PetscScalar *a;
  PetscInt size;
  PetscFunctionBeginUser;
  PetscCall(CreateRootVec(comm, name, n, &v));
  PetscCall(VecLoad(v, viewer));
  PetscCall(VecGetSize(v, &size));
  PetscCheck(size == n, comm, PETSC_ERR_FILE_UNEXPECTED,
             "-restart: dataset /%s has %" PetscInt_FMT " values, this run needs %" PetscInt_FMT,
             name, size, n);
  PetscCall(VecGetArrayRead(v, &a));
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  if (rank == 0)
    for (PetscInt i = 0; i < n; ++i) data[i] = a[i];
  PetscCall(VecRestoreArrayRead(v, &a));
  PetscCall(VecDestroy(&v));
  PetscCallMPI(MPI_Bcast(data, (int)n, MPIU_SCALAR, 0, comm));
  PetscFunctionReturn(0);
}

// The scalar attributes of /rods, in the order they are written; the last ones with the value
// that a checkpoint written before them is read with.
template <class F> PetscErrorCode ForEachAttribute(Checkpoint &c, F &&f) {
  static const PetscReal unknown_length = 0;
  static const PetscInt unknown_model = -1, unknown_pairs = 0;
  PetscFunctionBeginUser;
  PetscCall(f("time", PETSC_REAL, &c.time, nullptr));
  PetscCall(f("step", PETSC_INT, &c.step, nullptr));
  PetscCall(f("dt", PETSC_REAL, &c.dt, nullptr));
  PetscCall(f("next_output", PETSC_REAL, &c.next_output, nullptr));
  PetscCall(f("next_checkpoint", PETSC_REAL, &c.next_checkpoint, nullptr));
  PetscCall(f("rod_count", PETSC_INT, &c.rod_count, nullptr));
  PetscCall(f("nodes", PETSC_INT, &c.nodes, nullptr));
  PetscCall(f("markers", PETSC_INT, &c.markers, nullptr));
  PetscCall(f("marker_seedings", PETSC_INT, &c.marker_seedings, nullptr));
  for (int d = 0; d < 3; ++d)
    PetscCall(f(("grid_n" + std::to_string(d)).c_str(), PETSC_INT, &c.grid_n[d], nullptr));
  for (int d = 0; d < 3; ++d)
    PetscCall(f(("domain_length" + std::to_string(d)).c_str(), PETSC_REAL, &c.domain_length[d],
                &unknown_length));
  PetscCall(f("fluid_model", PETSC_INT, &c.fluid_model, &unknown_model));
  PetscCall(f("contact_pairs", PETSC_INT, &c.contact_pairs, &unknown_pairs));
  PetscFunctionReturn(0);
}

} // namespace

namespace {

// Every dataset and attribute of c into the new file `path`.
PetscErrorCode WriteFile(MPI_Comm comm, const std::string &path, const Checkpoint &c) {
  PetscViewer viewer;
  char *options;
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5Open(comm, path.c_str(), FILE_MODE_WRITE, &viewer));
  PetscCall(WriteRootArray(viewer, comm, "rods", c.state.data(), (PetscInt)c.state.size()));
  if (!c.tip_phase.empty())
    PetscCall(WriteRootArray(viewer, comm, "tip_phase", c.tip_phase.data(),
                             (PetscInt)c.tip_phase.size()));
  if (!c.motor_angle.empty())
    PetscCall(WriteRootArray(viewer, comm, "motor_angle", c.motor_angle.data(),
                             (PetscInt)c.motor_angle.size()));
  if (c.contact_pairs)
    PetscCall(WriteRootArray(viewer, comm, "contact_forces", c.contact_forces.data(),
                             3 * c.contact_pairs));
  if (c.fluid_velocity) {
    PetscCall(PetscObjectSetName((PetscObject)c.fluid_velocity, "fluid_velocity"));
    PetscCall(VecView(c.fluid_velocity, viewer));
  }
  if (c.markers) {
    PetscCall(WriteRootArray(viewer, comm, "markers", c.marker_positions.data(), 3 * c.markers));
    PetscCall(
        WriteRootArray(viewer, comm, "marker_seed_time", c.marker_seed_time.data(), c.markers));
  }
  Checkpoint header = c;
  PetscCall(ForEachAttribute(
      header, [&](const char *name, PetscDataType type, void *value, const void *) {
        return PetscViewerHDF5WriteAttribute(viewer, "rods", name, type, value);
      }));
  PetscCall(WriteRootArray(viewer, comm, "rod_parameters", c.rod_parameters.data(),
                           (PetscInt)c.rod_parameters.size()));
  PetscCall(WriteRootArray(viewer, comm, "hook_parameters", c.hook_parameters.data(),
                           (PetscInt)c.hook_parameters.size()));
  PetscCall(PetscOptionsGetAll(nullptr, &options));
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "options", PETSC_STRING, options));
  PetscCall(PetscFree(options));
  PetscCall(PetscViewerDestroy(&viewer));
  PetscFunctionReturn(0);
}

// Runs f with PETSc's errors (an HDF5 call that failed) returned instead of printed, and HDF5's
// error stack not printed either.
template <class F> PetscErrorCode Quietly(F &&f, PetscErrorCode *result, int *err) {
  H5E_auto2_t handler;
  void *data;
  PetscFunctionBeginUser;
  H5Eget_auto2(H5E_DEFAULT, &handler, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
  errno = 0;
  *result = f();
  *err = errno ? errno : EIO;
  PetscCall(PetscPopErrorHandler());
  H5Eset_auto2(H5E_DEFAULT, handler, data);
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode CheckpointWrite(MPI_Comm comm, const std::string &path, const Checkpoint &c) {
  const std::string tmp = path + ".tmp";
  PetscMPIInt rank;
  PetscErrorCode failed = 0;
  int err = 0;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCall(Quietly([&] { return WriteFile(comm, tmp, c); }, &failed, &err));
  if (failed && rank == 0) {
    std::remove(tmp.c_str());
    // HDF5 does not keep the errno of a failed write: a disk with less room than the data (and
    // 64 KiB for the metadata) was full.
    PetscInt fluid = 0;
    if (c.fluid_velocity) PetscCall(VecGetSize(c.fluid_velocity, &fluid));
    const double need = 8.0 * (c.state.size() + c.tip_phase.size() + c.motor_angle.size() +
                               c.contact_forces.size() + c.hook_parameters.size() +
                               c.marker_positions.size() + c.marker_seed_time.size() + fluid) +
                        65536;
    const size_t slash = path.find_last_of('/');
    struct statvfs fs;
    if (statvfs(slash == std::string::npos ? "." : path.substr(0, slash).c_str(), &fs) == 0 &&
        (double)fs.f_bavail * fs.f_frsize < need)
      err = ENOSPC;
  }
  PetscCallMPI(MPI_Bcast(&err, 1, MPI_INT, 0, comm));
  PetscCheck(!failed, comm, PETSC_ERR_FILE_WRITE, "%s", WriteFailure(path, err).c_str());
  int renamed = 0;
  if (rank == 0) renamed = std::rename(tmp.c_str(), path.c_str()) == 0;
  PetscCallMPI(MPI_Bcast(&renamed, 1, MPI_INT, 0, comm));
  PetscCheck(renamed, comm, PETSC_ERR_FILE_WRITE, "cannot rename %s to %s", tmp.c_str(),
             path.c_str());
  PetscFunctionReturn(0);
}

namespace {

PetscErrorCode ReadHeader(MPI_Comm comm, const std::string &path, Checkpoint &c) {
  PetscViewer viewer;
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5Open(comm, path.c_str(), FILE_MODE_READ, &viewer));
  PetscBool has;
  PetscCall(PetscViewerHDF5HasAttribute(viewer, "rods", "step", &has));
  PetscCheck(has, comm, PETSC_ERR_FILE_UNEXPECTED, "no /rods with a step");
  PetscCall(ForEachAttribute(
      c, [&](const char *name, PetscDataType type, void *value, const void *unknown) {
        return PetscViewerHDF5ReadAttribute(viewer, "rods", name, type, unknown, value);
      }));
  PetscCall(PetscViewerHDF5HasDataset(viewer, "/rod_parameters", &has));
  c.rod_parameters.assign(has ? Checkpoint::kRodParameters * c.rod_count : 0, 0.0);
  if (has)
    PetscCall(ReadRootArray(viewer, comm, "rod_parameters", c.rod_parameters.data(),
                            (PetscInt)c.rod_parameters.size()));
  PetscCall(PetscViewerHDF5HasDataset(viewer, "/hook_parameters", &has));
  c.hook_parameters.assign(has ? Checkpoint::kHookParameters * c.rod_count : 0, 0.0);
  if (has)
    PetscCall(ReadRootArray(viewer, comm, "hook_parameters", c.hook_parameters.data(),
                            (PetscInt)c.hook_parameters.size()));
  PetscCall(PetscViewerDestroy(&viewer));
  PetscFunctionReturn(0);
}

PetscErrorCode ReadData(MPI_Comm comm, const std::string &path, Checkpoint &c) {
  PetscViewer viewer;
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5Open(comm, path.c_str(), FILE_MODE_READ, &viewer));
  PetscCall(ReadRootArray(viewer, comm, "rods", c.state.data(), (PetscInt)c.state.size()));
  if (!c.tip_phase.empty())
    PetscCall(
        ReadRootArray(viewer, comm, "tip_phase", c.tip_phase.data(), (PetscInt)c.tip_phase.size()));
  PetscBool has;
  PetscCall(PetscViewerHDF5HasDataset(viewer, "/motor_angle", &has));
  if (!has) c.motor_angle.clear();
  if (!c.motor_angle.empty())
    PetscCall(ReadRootArray(viewer, comm, "motor_angle", c.motor_angle.data(),
                            (PetscInt)c.motor_angle.size()));
  if (c.fluid_velocity) {
    PetscCall(PetscObjectSetName((PetscObject)c.fluid_velocity, "fluid_velocity"));
    PetscCall(VecLoad(c.fluid_velocity, viewer));
  }
  c.contact_forces.resize(3 * c.contact_pairs);
  if (c.contact_pairs)
    PetscCall(ReadRootArray(viewer, comm, "contact_forces", c.contact_forces.data(),
                            3 * c.contact_pairs));
  c.marker_positions.resize(3 * c.markers);
  c.marker_seed_time.resize(c.markers);
  if (c.markers) {
    PetscCall(ReadRootArray(viewer, comm, "markers", c.marker_positions.data(), 3 * c.markers));
    PetscCall(
        ReadRootArray(viewer, comm, "marker_seed_time", c.marker_seed_time.data(), c.markers));
  }
  PetscCall(PetscViewerDestroy(&viewer));
  PetscFunctionReturn(0);
}

constexpr const char *kNotACheckpoint = "-restart %s: checkpoint is truncated or not a flagella "
                                        "checkpoint";

} // namespace

// PETSc's HDF5 viewer fails on a file that is not HDF5 or is truncated with HDF5's words; these
// say what it means for a restart.
PetscErrorCode CheckpointReadHeader(MPI_Comm comm, const std::string &path, Checkpoint &c) {
  PetscFunctionBeginUser;
  struct stat st;
  int kind = stat(path.c_str(), &st) != 0 ? 0 : S_ISDIR(st.st_mode) ? 2 : 1; // none, dir, file
  if (kind == 1) {
    std::ifstream probe(path);
    kind = probe ? 1 : 0;
  }
  htri_t hdf5 = -1;
  if (kind == 1) {
    // H5Fis_hdf5 on a file that is not HDF5 prints HDF5's error stack unless it is silenced.
    H5E_auto2_t handler;
    void *data;
    H5Eget_auto2(H5E_DEFAULT, &handler, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    hdf5 = H5Fis_hdf5(path.c_str());
    H5Eset_auto2(H5E_DEFAULT, handler, data);
  }
  int checks[2] = {kind, hdf5 > 0};
  PetscCallMPI(MPI_Bcast(checks, 2, MPI_INT, 0, comm));
  PetscCheck(checks[0] != 0, comm, PETSC_ERR_FILE_OPEN, "-restart %s: cannot read the file",
             path.c_str());
  PetscCheck(checks[0] != 2, comm, PETSC_ERR_FILE_OPEN, "-restart %s: %s is a directory",
             path.c_str(), path.c_str());
  PetscCheck(checks[1], comm, PETSC_ERR_FILE_UNEXPECTED, kNotACheckpoint, path.c_str());
  PetscErrorCode failed = 0;
  int err = 0;
  PetscCall(Quietly([&] { return ReadHeader(comm, path, c); }, &failed, &err));
  PetscCheck(!failed, comm, PETSC_ERR_FILE_UNEXPECTED, kNotACheckpoint, path.c_str());
  PetscFunctionReturn(0);
}

PetscErrorCode CheckpointReadData(MPI_Comm comm, const std::string &path, Checkpoint &c) {
  PetscErrorCode failed = 0;
  int err = 0;
  PetscFunctionBeginUser;
  PetscCall(Quietly([&] { return ReadData(comm, path, c); }, &failed, &err));
  PetscCheck(!failed, comm, PETSC_ERR_FILE_UNEXPECTED, kNotACheckpoint, path.c_str());
  PetscFunctionReturn(0);
}

} // namespace flagella
