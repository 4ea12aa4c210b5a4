// Checkpoint and restart of a run, in one HDF5 file per checkpoint (PETSc's HDF5 viewer):
//   /rods            the Lagrangian state Vec (rod.hpp layout), written by rank 0
//   /fluid_velocity  the face velocity of a model that carries one (Navier-Stokes)
//   /tip_phase       the unwrapped tip phase of every pair (for continuous pairs.csv rows)
//   attributes of /rods: time, step, dt, next_output, next_checkpoint, grid_n (3), nodes,
//   rods, and options (the resolved options database as text).
// The file is written as D/checkpoint_<step>.h5.tmp and renamed when complete, so a crash
// never leaves a truncated checkpoint under the final name.
#include "simulation.hpp"

#include <petscviewerhdf5.h>

#include <cstdio>
#include <fstream>
#include <sstream>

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

// Keeps the header and the rows of a CSV file whose first column (the step) is <= step.
bool TruncateCsv(const std::string &path, PetscInt step) {
  std::ifstream in(path);
  if (!in) return true; // nothing written yet
  std::ostringstream kept;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (header || std::atoll(line.c_str()) <= step) kept << line << '\n';
    header = false;
  }
  in.close();
  const std::string tmp = path + ".tmp";
  std::ofstream out(tmp);
  out << kept.str();
  out.close();
  return out && std::rename(tmp.c_str(), path.c_str()) == 0;
}

} // namespace

PetscErrorCode Simulation::WriteCheckpoint(PetscInt step, PetscReal t, PetscReal dt, Vec Y) {
  const std::string path = params_.output_dir + "/checkpoint_" + std::to_string(step) + ".h5";
  const std::string tmp = path + ".tmp";
  PetscViewer viewer;
  PetscInt n;
  const PetscScalar *y;
  char *options;
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5Open(comm_, tmp.c_str(), FILE_MODE_WRITE, &viewer));
  PetscCall(VecGetSize(Y, &n));
  PetscCall(VecGetArrayRead(Y, &y));
  PetscCall(WriteRootArray(viewer, comm_, "rods", y, n));
  PetscCall(VecRestoreArrayRead(Y, &y));
  std::vector<PetscScalar> phase(tip_phase_.begin(), tip_phase_.end());
  phase.resize(rods_.rods.size() * (rods_.rods.size() - 1) / 2, 0.0);
  if (!phase.empty())
    PetscCall(WriteRootArray(viewer, comm_, "tip_phase", phase.data(), (PetscInt)phase.size()));
  if (fluid_ && fluid_->StateVelocity()) {
    PetscCall(PetscObjectSetName((PetscObject)fluid_->StateVelocity(), "fluid_velocity"));
    PetscCall(VecView(fluid_->StateVelocity(), viewer));
  }
  const PetscInt markers = (PetscInt)markers_X_.size();
  if (markers) {
    PetscCall(WriteRootArray(viewer, comm_, "markers", markers_X_.data()->data(), 3 * markers));
    PetscCall(
        WriteRootArray(viewer, comm_, "marker_seed_time", markers_seed_time_.data(), markers));
  }
  const PetscInt rods = (PetscInt)rods_.rods.size(), nodes = rods_.NumNodes();
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "time", PETSC_REAL, &t));
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "step", PETSC_INT, &step));
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "dt", PETSC_REAL, &dt));
  PetscCall(
      PetscViewerHDF5WriteAttribute(viewer, "rods", "next_output", PETSC_REAL, &next_output_));
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "next_checkpoint", PETSC_REAL,
                                          &next_checkpoint_));
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "rod_count", PETSC_INT, &rods));
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "nodes", PETSC_INT, &nodes));
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "markers", PETSC_INT, &markers));
  const PetscInt seedings = (PetscInt)next_seeding_;
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "marker_seedings", PETSC_INT, &seedings));
  const PetscInt grid_n[3] = {have_grid_ ? grid_.n[0] : 0, have_grid_ ? grid_.n[1] : 0,
                              have_grid_ ? grid_.n[2] : 0};
  for (int d = 0; d < 3; ++d) {
    const std::string name = "grid_n" + std::to_string(d);
    PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", name.c_str(), PETSC_INT, &grid_n[d]));
  }
  PetscCall(PetscOptionsGetAll(nullptr, &options));
  PetscCall(PetscViewerHDF5WriteAttribute(viewer, "rods", "options", PETSC_STRING, options));
  PetscCall(PetscFree(options));
  PetscCall(PetscViewerDestroy(&viewer));
  int renamed = 0;
  if (rank_ == 0) renamed = std::rename(tmp.c_str(), path.c_str()) == 0;
  PetscCallMPI(MPI_Bcast(&renamed, 1, MPI_INT, 0, comm_));
  PetscCheck(renamed, comm_, PETSC_ERR_FILE_WRITE, "cannot rename %s to %s", tmp.c_str(),
             path.c_str());
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::ReadCheckpoint(const std::string &path) {
  PetscViewer viewer;
  PetscInt step, rods, nodes;
  PetscReal t, dt;
  PetscFunctionBeginUser;
  {
    std::ifstream probe(path);
    int readable = (bool)probe;
    PetscCallMPI(MPI_Bcast(&readable, 1, MPI_INT, 0, comm_));
    PetscCheck(readable, comm_, PETSC_ERR_FILE_OPEN, "-restart %s: cannot read the file",
               path.c_str());
  }
  PetscCall(PetscViewerHDF5Open(comm_, path.c_str(), FILE_MODE_READ, &viewer));
  PetscBool has;
  PetscCall(PetscViewerHDF5HasAttribute(viewer, "rods", "step", &has));
  PetscCheck(has, comm_, PETSC_ERR_FILE_UNEXPECTED,
             "-restart %s: not a flagella checkpoint (no /rods with a step)", path.c_str());
  PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", "time", PETSC_REAL, nullptr, &t));
  PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", "step", PETSC_INT, nullptr, &step));
  PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", "dt", PETSC_REAL, nullptr, &dt));
  PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", "next_output", PETSC_REAL, nullptr,
                                         &next_output_));
  PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", "next_checkpoint", PETSC_REAL, nullptr,
                                         &next_checkpoint_));
  PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", "rod_count", PETSC_INT, nullptr, &rods));
  PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", "nodes", PETSC_INT, nullptr, &nodes));
  PetscCheck(rods == (PetscInt)rods_.rods.size() && nodes == rods_.NumNodes(), comm_,
             PETSC_ERR_ARG_INCOMP,
             "-restart %s: the checkpoint has %" PetscInt_FMT " rods with %" PetscInt_FMT
             " nodes in all, the options give %zu rods with %" PetscInt_FMT " nodes",
             path.c_str(), rods, nodes, rods_.rods.size(), rods_.NumNodes());
  for (int d = 0; d < 3; ++d) {
    const std::string name = "grid_n" + std::to_string(d);
    PetscInt n;
    PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", name.c_str(), PETSC_INT, nullptr, &n));
    const PetscInt here = have_grid_ ? grid_.n[d] : 0;
    PetscCheck(n == here, comm_, PETSC_ERR_ARG_INCOMP,
               "-restart %s: the checkpoint's grid has %" PetscInt_FMT
               " cells in direction %d, -grid_n gives %" PetscInt_FMT,
               path.c_str(), n, d, here);
  }
  PetscInt n;
  PetscScalar *y;
  PetscCall(VecGetSize(Y_, &n));
  PetscCall(VecGetArray(Y_, &y));
  PetscCall(ReadRootArray(viewer, comm_, "rods", y, n));
  PetscCall(VecRestoreArray(Y_, &y));
  const size_t pairs = rods_.rods.size() * (rods_.rods.size() - 1) / 2;
  if (pairs) {
    std::vector<PetscScalar> phase(pairs);
    PetscCall(ReadRootArray(viewer, comm_, "tip_phase", phase.data(), (PetscInt)pairs));
    tip_phase_.assign(phase.begin(), phase.end());
  }
  if (fluid_ && fluid_->StateVelocity()) {
    PetscCall(PetscObjectSetName((PetscObject)fluid_->StateVelocity(), "fluid_velocity"));
    PetscCall(VecLoad(fluid_->StateVelocity(), viewer));
  }
  PetscInt markers, seedings;
  PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", "markers", PETSC_INT, nullptr, &markers));
  PetscCall(PetscViewerHDF5ReadAttribute(viewer, "rods", "marker_seedings", PETSC_INT, nullptr,
                                         &seedings));
  PetscCheck((markers > 0) == (bool)markers_enabled_, comm_, PETSC_ERR_ARG_INCOMP,
             "-restart %s: the checkpoint has %" PetscInt_FMT " markers but -markers is %s",
             path.c_str(), markers, markers_enabled_ ? "given" : "not given");
  markers_X_.resize(markers);
  markers_seed_time_.resize(markers);
  if (markers) {
    PetscCall(ReadRootArray(viewer, comm_, "markers", markers_X_.data()->data(), 3 * markers));
    PetscCall(ReadRootArray(viewer, comm_, "marker_seed_time", markers_seed_time_.data(), markers));
  }
  next_seeding_ = (size_t)seedings;
  PetscCall(PetscViewerDestroy(&viewer));
  PetscCall(TSSetTime(ts_, t));
  PetscCall(TSSetStepNumber(ts_, step));
  // An adaptive step continues from the controller's last step; a fixed one is -ts_dt, so a
  // run stopped as unstable can continue from its last good state with a smaller step.
  TSAdapt adapt;
  TSAdaptType adapt_type;
  PetscBool fixed;
  PetscCall(TSGetAdapt(ts_, &adapt));
  PetscCall(TSAdaptGetType(adapt, &adapt_type));
  PetscCall(PetscStrcmp(adapt_type, TSADAPTNONE, &fixed));
  if (!fixed) PetscCall(TSSetTimeStep(ts_, dt));
  PetscFunctionReturn(0);
}

PetscErrorCode Simulation::RestoreOutputIndex(PetscInt step, PetscReal t) {
  PetscFunctionBeginUser;
  if (rank_ == 0) {
    bool ok = true;
    for (TimeSeriesIndex *series : {&rods_series_, &markers_series_, &fluid_series_}) {
      series->Read();
      series->Truncate(t);
      ok = ok && series->Write();
    }
    PetscCheck(ok && TruncateCsv(params_.output_dir + "/rods.csv", step) &&
                   TruncateCsv(params_.output_dir + "/pairs.csv", step),
               PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
               "-restart: cannot update the output index of %s", params_.output_dir.c_str());
  }
  PetscFunctionReturn(0);
}

} // namespace flagella
