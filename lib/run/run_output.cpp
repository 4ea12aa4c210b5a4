// The files of a run (run_output.hpp).
#include "run/run_output.hpp"

#include "io/fluid_output.hpp"
#include "io/write_file.hpp"
#include "rod/diagnostics.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <tuple>

namespace flagella {

namespace {

// mkdir -p
bool MakeDirectories(const std::string &path) {
  std::string partial;
  std::stringstream in(path);
  std::string part;
  if (!path.empty() && path[0] == '/') partial = "/";
  while (std::getline(in, part, '/')) {
    if (part.empty()) continue;
    partial += part + "/";
    if (mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) return false;
  }
  return true;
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
  return WriteFileWhole(path, kept.str());
}

// The step in the name of a file a run writes per output or checkpoint (rods_<step>.vtp,
// markers_<step>.vtp, fluid_<step>.vti, .pvti and _<rank>.vti, checkpoint_<step>.h5, and their
// .tmp); -2 for the run's other files but status.json and options.txt (the CSV files, the
// series and their .tmp); -1 for any other name.
long long OutputStep(const std::string &name) {
  static const std::regex stepped(
      R"((rods|markers|fluid|checkpoint)_([0-9]+)(_[0-9]+)?\.(vtp|vti|pvti|h5)(\.tmp)?)");
  static const std::regex fixed(R"((rods|pairs)\.csv(\.tmp)?|(rods|markers|fluid)\.pvd(\.tmp)?)");
  std::smatch m;
  if (std::regex_match(name, m, stepped)) return std::stoll(m[2]);
  return std::regex_match(name, fixed) ? -2 : -1;
}

// A JSON string literal.
std::string JsonString(const std::string &s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out + "\"";
}

} // namespace

PetscErrorCode RunOutput::Open(MPI_Comm comm, const std::string &dir, const RodSet &rods,
                               bool restart, PetscInt step, PetscReal t) {
  PetscFunctionBeginUser;
  comm_ = comm;
  dir_ = dir;
  rods_ = &rods;
  std::error_code ec;
  dir_absolute_ = std::filesystem::absolute(dir, ec).lexically_normal().string();
  PetscCallMPI(MPI_Comm_rank(comm, &rank_));
  int made = rank_ == 0 ? (MakeDirectories(dir) ? 0 : errno) : 0;
  if (made == 0 && rank_ == 0 && !std::filesystem::is_directory(dir, ec)) made = ENOTDIR;
  PetscCallMPI(MPI_Bcast(&made, 1, MPI_INT, 0, comm));
  PetscCheck(made == 0, comm, PETSC_ERR_FILE_OPEN,
             "-output_dir %s: cannot create the directory (%s)", dir.c_str(), std::strerror(made));
  if (rank_ == 0) RemoveStale(restart ? step : -1);
  // Through a temporary file, checked before its close.
  const std::string options = dir + "/options.txt", tmp = options + ".tmp";
  PetscViewer viewer;
  FILE *f = nullptr;
  PetscCall(PetscViewerASCIIOpen(comm, tmp.c_str(), &viewer));
  PetscCall(PetscOptionsView(nullptr, viewer));
  PetscCall(PetscViewerASCIIGetPointer(viewer, &f));
  int err = rank_ == 0 && (std::fflush(f) != 0 || std::ferror(f)) ? (errno ? errno : EIO) : 0;
  PetscCall(PetscViewerDestroy(&viewer));
  if (rank_ == 0 && !err && std::rename(tmp.c_str(), options.c_str()) != 0) err = errno;
  if (rank_ == 0 && err) std::remove(tmp.c_str());
  PetscCallMPI(MPI_Bcast(&err, 1, MPI_INT, 0, comm));
  PetscCheck(!err, comm, PETSC_ERR_FILE_WRITE, "%s", WriteFailure(options, err).c_str());
  PetscCall(WriteStatus("running", "", step, t, false));
  // The rods as resolved (ds rounded so that the length is exact, handedness as a sign).
  PetscCall(RodSetView(rods, PETSC_VIEWER_STDOUT_(comm)));
  rods_series_ = TimeSeriesIndex(dir + "/rods.pvd");
  markers_series_ = TimeSeriesIndex(dir + "/markers.pvd");
  fluid_series_ = TimeSeriesIndex(dir + "/fluid.pvd");
  if (restart) PetscCall(Restore(step, t));
  if (rank_ == 0) {
    PetscCall(OpenCsv("rods.csv", restart,
                      "step,time,rod,max_stretch,max_shear,energy,motor_torque,motor_power,"
                      "helix_radius,helix_pitch,wave_speed,motor_frequency,motor_angle\n",
                      &rods_csv_));
    if (rods.rods.size() >= 2)
      PetscCall(OpenCsv("pairs.csv", restart,
                        "step,time,rod_a,rod_b,distal_separation,linking_number,tip_phase,"
                        "motor_phase\n",
                        &pairs_csv_));
  }
  PetscFunctionReturn(0);
}

// A CSV file of the run, continued when append and it has a header already, else new with
// `header`.
PetscErrorCode RunOutput::OpenCsv(const std::string &name, bool append, const char *header,
                                  FILE **f) {
  const std::string path = dir_ + "/" + name;
  PetscFunctionBeginUser;
  std::error_code ec;
  append = append && std::filesystem::file_size(path, ec) > 0 && !ec;
  *f = std::fopen(path.c_str(), append ? "a" : "w");
  PetscCheck(*f, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "%s", WriteFailure(path, errno).c_str());
  if (!append)
    PetscCheck(std::fputs(header, *f) >= 0 && std::fflush(*f) == 0, PETSC_COMM_SELF,
               PETSC_ERR_FILE_WRITE, "%s", WriteFailure(path, errno).c_str());
  PetscFunctionReturn(0);
}

void RunOutput::RemoveStale(PetscInt after) {
  std::error_code ec;
  size_t removed = 0;
  for (const auto &entry : std::filesystem::directory_iterator(dir_, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::string name = entry.path().filename().string();
    const long long step = OutputStep(name);
    const bool tmp = name.size() > 4 && name.compare(name.size() - 4, 4, ".tmp") == 0;
    // A restart keeps the series and CSV files (Restore cuts them) and the steps up to its own.
    const bool stale = step != -1 && (after < 0 || tmp || step > after);
    if (stale) removed += std::filesystem::remove(entry.path(), ec);
  }
  if (removed)
    PetscCallVoid(PetscPrintf(PETSC_COMM_SELF, "flagella: removed %zu files of an earlier run %s\n",
                              removed,
                              after >= 0 ? "after the restart's step" : "from the directory"));
}

// The series and the CSV files as they were at (step, t).
PetscErrorCode RunOutput::Restore(PetscInt step, PetscReal t) {
  PetscFunctionBeginUser;
  if (rank_ == 0) {
    bool ok = true;
    for (TimeSeriesIndex *series : {&rods_series_, &markers_series_, &fluid_series_})
      if (series->Read()) { // no index is written for an output that has none
        series->Truncate(t);
        ok = ok && series->Write();
      }
    ok = ok && TruncateCsv(dir_ + "/rods.csv", step) && TruncateCsv(dir_ + "/pairs.csv", step);
    PetscCheck(ok, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "-restart: %s",
               WriteFailure(dir_ + "/ (the series and CSV files)", errno).c_str());
  }
  PetscFunctionReturn(0);
}

PetscErrorCode RunOutput::WriteStatus(const char *status, const std::string &reason, PetscInt step,
                                      PetscReal t, bool checkpoint, PetscInt steps_taken,
                                      double wall_time, double mean_dt) {
  PetscFunctionBeginUser;
  if (rank_ != 0) PetscFunctionReturn(0);
  std::ostringstream json;
  json.precision(17);
  json << "{\"status\": " << JsonString(status) << ", \"reason\": " << JsonString(reason)
       << ", \"step\": " << step << ", \"time\": " << (double)t << ", \"checkpoint\": "
       << (checkpoint ? JsonString("checkpoint_" + std::to_string(step) + ".h5") : "null")
       << ", \"steps_taken\": " << steps_taken << ", \"wall_time\": " << wall_time
       << ", \"mean_dt\": ";
  if (steps_taken > 0)
    json << mean_dt;
  else
    json << "null";
  json << ", \"output_dir\": " << JsonString(dir_absolute_) << "}\n";
  // Written whole and renamed, so a reader never sees half of it.
  const std::string path = dir_ + "/status.json";
  PetscCheck(WriteFileWhole(path, json.str()), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s",
             WriteFailure(path, errno).c_str());
  PetscFunctionReturn(0);
}

PetscErrorCode RunOutput::WriteRods(PetscInt step, PetscReal t, const std::vector<RodNodes> &nodes,
                                    const std::vector<RodLoads> &loads,
                                    const std::vector<RodVelocities> &velocities,
                                    const std::vector<double> &motor_angle,
                                    const std::vector<double> &motor_rate) {
  PetscFunctionBeginUser;
  if (rank_ != 0) PetscFunctionReturn(0);
  RodPolyData data;
  std::vector<Eigen::Vector3d> D[3], f, n, V;
  std::vector<double> strain;
  for (size_t r = 0; r < nodes.size(); ++r) {
    const RodParams &rod = rods_->rods[r];
    const size_t M = nodes[r].size();
    for (size_t k = 0; k < M; ++k) {
      data.X.push_back(nodes[r].X[k]);
      data.rod.push_back((int)r);
      const Eigen::Matrix3d triad = TriadFromQuaternion(nodes[r].q[k]);
      for (int i = 0; i < 3; ++i) D[i].push_back(triad.col(i));
      f.push_back(loads[r].f[k]);
      n.push_back(loads[r].n[k]);
      V.push_back(velocities[r].V[k]);
      // Segment k, k+1 (the last node repeats the last segment).
      const size_t j = std::min(k, M - 2);
      const HalfPoint hp = ComputeHalfPoint(SegmentMaterial(rod.material, j), rod.ds, nodes[r].X[j],
                                            nodes[r].X[j + 1], nodes[r].q[j], nodes[r].q[j + 1]);
      strain.push_back(hp.strain.cwiseAbs().maxCoeff());
    }
  }
  data.vectors = {{"D1", D[0]}, {"D2", D[1]},  {"D3", D[2]},
                  {"force", f}, {"torque", n}, {"velocity", V}};
  data.scalars = {{"strain", strain}};
  const std::string name = "rods_" + std::to_string(step) + ".vtp";
  PetscCheck(WriteRodPolyData(dir_ + "/" + name, data), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s",
             WriteFailure(dir_ + "/" + name, errno).c_str());
  rods_series_.Add(t, name);
  PetscCheck(rods_series_.Write(), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s",
             WriteFailure(dir_ + "/rods.pvd", errno).c_str());
  PetscCall(WriteDiagnostics(step, t, nodes, loads, velocities, motor_angle, motor_rate));
  PetscFunctionReturn(0);
}

PetscErrorCode RunOutput::WriteMarkers(PetscInt step, PetscReal t,
                                       const std::vector<Eigen::Vector3d> &X,
                                       const std::vector<double> &seed_time) {
  PetscFunctionBeginUser;
  if (rank_ != 0) PetscFunctionReturn(0);
  const std::string name = "markers_" + std::to_string(step) + ".vtp";
  PetscCheck(WriteMarkerPolyData(dir_ + "/" + name, X, seed_time), PETSC_COMM_SELF,
             PETSC_ERR_FILE_WRITE, "%s", WriteFailure(dir_ + "/" + name, errno).c_str());
  markers_series_.Add(t, name);
  PetscCheck(markers_series_.Write(), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s",
             WriteFailure(dir_ + "/markers.pvd", errno).c_str());
  PetscFunctionReturn(0);
}

PetscErrorCode RunOutput::WriteFluid(PetscInt step, PetscReal t, const Grid &grid, Vec u, Vec p) {
  std::string name;
  PetscFunctionBeginUser;
  PetscCall(WriteFluidFields(grid, u, p, dir_, "fluid_" + std::to_string(step), &name));
  if (rank_ == 0) {
    fluid_series_.Add(t, name);
    PetscCheck(fluid_series_.Write(), PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s",
               WriteFailure(dir_ + "/fluid.pvd", errno).c_str());
  }
  PetscFunctionReturn(0);
}

PetscErrorCode RunOutput::WriteDiagnostics(PetscInt step, PetscReal t,
                                           const std::vector<RodNodes> &nodes,
                                           const std::vector<RodLoads> &loads,
                                           const std::vector<RodVelocities> &velocities,
                                           const std::vector<double> &motor_angle,
                                           const std::vector<double> &motor_rate) {
  PetscFunctionBeginUser;
  // Where this output's rows start, to cut a file back to when a row cannot be written whole.
  const long rods_end = std::ftell(rods_csv_), pairs_end = pairs_csv_ ? std::ftell(pairs_csv_) : 0;
  for (size_t r = 0; r < nodes.size(); ++r) {
    const RodParams &rod = rods_->rods[r];
    const size_t M = nodes[r].size();
    const RodMaxStrain s = MaxStrains(rod.material, rod.ds, nodes[r]);
    const Eigen::Vector3d axis = TriadFromQuaternion(nodes[r].q[0]).col(2);
    // The motor holds node 0 and takes its load: it applies -n_0 to the rod.
    const double torque = -loads[r].n[0].dot(axis);
    const double power = torque * motor_rate[r] + 0.0; // no -0
    const HelicalWave w = MeasureHelicalWave(nodes[r].X, velocities[r].V, M / 2, M - 1);
    std::fprintf(rods_csv_,
                 "%" PetscInt_FMT ",%.9e,%zu,%.6e,%.6e,%.9e,%.9e,%.9e,%.6e,%.6e,%.6e,%.9e,%.12e\n",
                 step, (double)t, r, s.stretch, std::max(s.shear1, s.shear2),
                 ElasticEnergy(rod.material, rod.ds, nodes[r]), torque, power, w.radius, w.pitch,
                 w.speed, motor_rate[r] / (2 * std::acos(-1.0)) + 0.0, motor_angle[r] + 0.0);
  }
  size_t pair = 0;
  for (size_t a = 0; a < nodes.size(); ++a)
    for (size_t b = a + 1; b < nodes.size(); ++b, ++pair) {
      const auto axis = [&](size_t r) { return TriadFromQuaternion(nodes[r].q[0]).col(2).eval(); };
      const double phase = Azimuth(nodes[a].X.back(), nodes[a].X[0], axis(a)) -
                           Azimuth(nodes[b].X.back(), nodes[b].X[0], axis(b));
      if (pair >= tip_phase_.size()) tip_phase_.push_back(phase);
      // Unwrap: continue from the previous output by the nearest multiple of 2 pi.
      const double two_pi = 2 * std::acos(-1.0);
      tip_phase_[pair] = phase + two_pi * std::round((tip_phase_[pair] - phase) / two_pi);
      std::fprintf(pairs_csv_, "%" PetscInt_FMT ",%.9e,%zu,%zu,%.6e,%.6e,%.6e,%.9e\n", step,
                   (double)t, a, b, DistalSeparation(nodes[a].X, nodes[b].X),
                   LinkingNumber(nodes[a].X, nodes[b].X), tip_phase_[pair],
                   motor_angle[a] - motor_angle[b] + 0.0);
    }
  for (auto [f, end, name] : {std::make_tuple(rods_csv_, rods_end, "rods.csv"),
                              std::make_tuple(pairs_csv_, pairs_end, "pairs.csv")}) {
    if (!f) continue;
    errno = 0;
    if (std::fflush(f) == 0 && !std::ferror(f)) continue;
    const int err = errno ? errno : EIO;
    if (ftruncate(fileno(f), end) == 0) std::clearerr(f);
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s",
            WriteFailure(dir_ + "/" + name, err).c_str());
  }
  PetscFunctionReturn(0);
}

PetscErrorCode RunOutput::Close() {
  PetscFunctionBeginUser;
  for (auto [f, name] :
       {std::make_pair(rods_csv_, "rods.csv"), std::make_pair(pairs_csv_, "pairs.csv")}) {
    errno = 0;
    PetscCheck(!f || std::fclose(f) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "%s",
               WriteFailure(dir_ + "/" + name, errno ? errno : EIO).c_str());
  }
  rods_csv_ = pairs_csv_ = nullptr;
  PetscFunctionReturn(0);
}

} // namespace flagella
