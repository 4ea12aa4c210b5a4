// ParaView output through VTK's XML writers: rods as poly lines (.vtp) and time series
// collections (.pvd) that ParaView opens as one series with the simulated times.
#pragma once

#include <Eigen/Dense>

#include <string>
#include <utility>
#include <vector>

namespace flagella {

struct RodPolyData {
  std::vector<Eigen::Vector3d> X; // all nodes, rod after rod, in node order
  std::vector<int> rod;           // rod index of each node
  std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>> vectors; // point arrays
  std::vector<std::pair<std::string, std::vector<double>>> scalars;          // point arrays
};

// Writes one poly line per rod to `path` (binary appended .vtp) through a temporary file
// that is renamed into place, so a reader never sees a partial file. Call on one rank.
// Returns false (errno says why; write_file.hpp) and leaves no file when writing fails.
bool WriteRodPolyData(const std::string &path, const RodPolyData &data);

// Writes tracer markers as points (one vertex cell each) with the point array `seed_time`,
// through a temporary file like WriteRodPolyData. Call on one rank.
bool WriteMarkerPolyData(const std::string &path, const std::vector<Eigen::Vector3d> &X,
                         const std::vector<double> &seed_time);

// A .pvd collection: datasets with their times. Write() rewrites the whole index through a
// temporary file that is renamed into place (false, errno set, when that fails).
class TimeSeriesIndex {
public:
  explicit TimeSeriesIndex(std::string path) : path_(std::move(path)) {}
  void Add(double time, const std::string &file) { entries_.emplace_back(time, file); }
  // Forgets entries later than `time` (used when a run restarts from a checkpoint).
  void Truncate(double time);
  // Replaces the entries by those of the file at the index's path; false (and no entries)
  // when there is no such file or it is empty.
  bool Read();
  bool Write() const;
  const std::vector<std::pair<double, std::string>> &entries() const { return entries_; }

private:
  std::string path_;
  std::vector<std::pair<double, std::string>> entries_;
};

} // namespace flagella
