// Rods and markers as VTK poly data, and .pvd time series (vtk_output.hpp).
#include "io/vtk_output.hpp"

#include "io/write_file.hpp"

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUtilities.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace flagella {

namespace {

vtkNew<vtkDoubleArray> MakeArray(const std::string &name, int components, vtkIdType tuples) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name.c_str());
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(tuples);
  return a;
}

// VTK's writers do not notice a write that fails when the file is closed (a full disk leaves a
// truncated file and success), so they write into a string that is written whole.
bool WritePolyData(const std::string &path, vtkPolyData *poly) {
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->WriteToOutputStringOn();
  writer->SetInputData(poly);
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  if (writer->Write() != 1) return false;
  return WriteFileWhole(path, writer->GetOutputString());
}

} // namespace

bool WriteRodPolyData(const std::string &path, const RodPolyData &data) {
  const vtkIdType count = (vtkIdType)data.X.size();
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(count);
  for (vtkIdType k = 0; k < count; ++k) points->SetPoint(k, data.X[k].data());

  vtkNew<vtkCellArray> lines;
  for (vtkIdType begin = 0; begin < count;) {
    vtkIdType end = begin;
    while (end < count && data.rod[end] == data.rod[begin]) ++end;
    lines->InsertNextCell(end - begin);
    for (vtkIdType k = begin; k < end; ++k) lines->InsertCellPoint(k);
    begin = end;
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetLines(lines);

  vtkNew<vtkIntArray> rod;
  rod->SetName("rod");
  rod->SetNumberOfTuples(count);
  for (vtkIdType k = 0; k < count; ++k) rod->SetValue(k, data.rod[k]);
  poly->GetPointData()->AddArray(rod);
  for (const auto &[name, values] : data.vectors) {
    auto a = MakeArray(name, 3, count);
    for (vtkIdType k = 0; k < count; ++k) a->SetTuple(k, values[k].data());
    poly->GetPointData()->AddArray(a);
  }
  for (const auto &[name, values] : data.scalars) {
    auto a = MakeArray(name, 1, count);
    for (vtkIdType k = 0; k < count; ++k) a->SetValue(k, values[k]);
    poly->GetPointData()->AddArray(a);
  }
  return WritePolyData(path, poly);
}

bool WriteMarkerPolyData(const std::string &path, const std::vector<Eigen::Vector3d> &X,
                         const std::vector<double> &seed_time) {
  const vtkIdType count = (vtkIdType)X.size();
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(count);
  vtkNew<vtkCellArray> verts;
  for (vtkIdType k = 0; k < count; ++k) {
    points->SetPoint(k, X[k].data());
    verts->InsertNextCell(1, &k);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetVerts(verts);
  auto t = MakeArray("seed_time", 1, count);
  for (vtkIdType k = 0; k < count; ++k) t->SetValue(k, seed_time[k]);
  poly->GetPointData()->AddArray(t);
  return WritePolyData(path, poly);
}

void TimeSeriesIndex::Truncate(double time) {
  std::vector<std::pair<double, std::string>> kept;
  for (const auto &e : entries_)
    if (e.first <= time) kept.push_back(e);
  entries_ = std::move(kept);
}

bool TimeSeriesIndex::Read() {
  entries_.clear();
  std::ifstream probe(path_);
  if (probe.peek() == std::ifstream::traits_type::eof()) return false; // missing or empty
  vtkXMLDataElement *root = vtkXMLUtilities::ReadElementFromFile(path_.c_str());
  if (!root) return true;
  if (vtkXMLDataElement *collection = root->FindNestedElementWithName("Collection"))
    for (int i = 0; i < collection->GetNumberOfNestedElements(); ++i) {
      vtkXMLDataElement *ds = collection->GetNestedElement(i);
      if (ds->GetAttribute("timestep") && ds->GetAttribute("file"))
        entries_.emplace_back(std::atof(ds->GetAttribute("timestep")), ds->GetAttribute("file"));
    }
  root->Delete();
  return true;
}

bool TimeSeriesIndex::Write() const {
  vtkNew<vtkXMLDataElement> root;
  root->SetName("VTKFile");
  root->SetAttribute("type", "Collection");
  root->SetAttribute("version", "0.1");
  vtkNew<vtkXMLDataElement> collection;
  collection->SetName("Collection");
  for (const auto &[time, file] : entries_) {
    vtkNew<vtkXMLDataElement> ds;
    ds->SetName("DataSet");
    std::ostringstream t;
    t.precision(17);
    t << time;
    ds->SetAttribute("timestep", t.str().c_str());
    ds->SetAttribute("part", "0");
    ds->SetAttribute("file", file.c_str());
    collection->AddNestedElement(ds);
  }
  root->AddNestedElement(collection);
  std::ostringstream text;
  vtkXMLUtilities::FlattenElement(root, text);
  return WriteFileWhole(path_, text.str());
}

} // namespace flagella
