// Rods and markers as VTK poly data, and .pvd time series (vtk_output.hpp).
#include "io/vtk_output.hpp"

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

bool RenameInto(const std::string &tmp, const std::string &path) {
  if (std::rename(tmp.c_str(), path.c_str()) == 0) return true;
  std::remove(tmp.c_str());
  return false;
}

bool WritePolyData(const std::string &path, vtkPolyData *poly) {
  const std::string tmp = path + ".tmp";
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetFileName(tmp.c_str());
  writer->SetInputData(poly);
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  if (writer->Write() != 1) {
    std::remove(tmp.c_str());
    return false;
  }
  return RenameInto(tmp, path);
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

void TimeSeriesIndex::Read() {
  entries_.clear();
  vtkXMLDataElement *root = vtkXMLUtilities::ReadElementFromFile(path_.c_str());
  if (!root) return;
  if (vtkXMLDataElement *collection = root->FindNestedElementWithName("Collection"))
    for (int i = 0; i < collection->GetNumberOfNestedElements(); ++i) {
      vtkXMLDataElement *ds = collection->GetNestedElement(i);
      if (ds->GetAttribute("timestep") && ds->GetAttribute("file"))
        entries_.emplace_back(std::atof(ds->GetAttribute("timestep")), ds->GetAttribute("file"));
    }
  root->Delete();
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
  const std::string tmp = path_ + ".tmp";
  if (vtkXMLUtilities::WriteElementToFile(root, tmp.c_str()) != 1) {
    std::remove(tmp.c_str());
    return false;
  }
  return RenameInto(tmp, path_);
}

} // namespace flagella
