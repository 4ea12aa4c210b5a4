// Rod output read back through VTK's own XML readers: one poly line per rod, node order,
// the named arrays; and the .pvd index lists the datasets with their times.
#include "io/vtk_output.hpp"

#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLUtilities.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

using namespace flagella;

namespace {

std::string TempDir() {
  char tmpl[] = "/tmp/flagella_vtk_XXXXXX";
  return std::string(mkdtemp(tmpl));
}

TEST(VtkOutput, RodsReadBackWithArrays) {
  RodPolyData data;
  std::vector<Eigen::Vector3d> D1;
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 5; ++k) {
      data.X.emplace_back(r, 0.1 * k, k * k);
      data.rod.push_back(r);
      D1.emplace_back(1, r, k);
    }
  data.vectors.emplace_back("D1", D1);
  data.scalars.emplace_back("s", std::vector<double>(10, 2.5));
  const std::string dir = TempDir(), path = dir + "/rods_0.vtp";
  ASSERT_TRUE(WriteRodPolyData(path, data));

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData *poly = reader->GetOutput();
  ASSERT_EQ(poly->GetNumberOfPoints(), 10);
  ASSERT_EQ(poly->GetNumberOfLines(), 2);
  vtkNew<vtkIdList> ids;
  poly->GetLines()->InitTraversal();
  for (int r = 0; r < 2; ++r) {
    ASSERT_TRUE(poly->GetLines()->GetNextCell(ids));
    ASSERT_EQ(ids->GetNumberOfIds(), 5);
    for (int k = 0; k < 5; ++k) EXPECT_EQ(ids->GetId(k), 5 * r + k);
  }
  double x[3];
  poly->GetPoint(8, x);
  EXPECT_DOUBLE_EQ(x[2], 9.0);
  vtkDataArray *d1 = poly->GetPointData()->GetArray("D1");
  ASSERT_NE(d1, nullptr);
  EXPECT_EQ(d1->GetNumberOfComponents(), 3);
  EXPECT_DOUBLE_EQ(d1->GetComponent(7, 2), 2.0);
  ASSERT_NE(poly->GetPointData()->GetArray("rod"), nullptr);
  EXPECT_EQ(poly->GetPointData()->GetArray("rod")->GetComponent(7, 0), 1.0);
  ASSERT_NE(poly->GetPointData()->GetArray("s"), nullptr);
  std::filesystem::remove_all(dir);
}

TEST(VtkOutput, SeriesIndexKeepsTimes) {
  const std::string dir = TempDir(), path = dir + "/rods.pvd";
  TimeSeriesIndex index(path);
  index.Add(0.0, "rods_0.vtp");
  index.Add(1e-3, "rods_10.vtp");
  index.Add(2e-3, "rods_20.vtp");
  index.Truncate(1.5e-3);
  ASSERT_TRUE(index.Write());
  vtkXMLDataElement *root = vtkXMLUtilities::ReadElementFromFile(path.c_str());
  ASSERT_NE(root, nullptr);
  EXPECT_STREQ(root->GetAttribute("type"), "Collection");
  vtkXMLDataElement *collection = root->GetNestedElement(0);
  ASSERT_EQ(collection->GetNumberOfNestedElements(), 2);
  EXPECT_STREQ(collection->GetNestedElement(1)->GetAttribute("file"), "rods_10.vtp");
  EXPECT_DOUBLE_EQ(std::atof(collection->GetNestedElement(1)->GetAttribute("timestep")), 1e-3);
  root->Delete();
  std::filesystem::remove_all(dir);
}

} // namespace

namespace {

TEST(VtkOutput, MarkersReadBackAsPoints) {
  const std::string dir = TempDir(), path = dir + "/markers_0.vtp";
  std::vector<Eigen::Vector3d> X = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  ASSERT_TRUE(WriteMarkerPolyData(path, X, {0.0, 0.0, 0.2}));
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData *poly = reader->GetOutput();
  ASSERT_EQ(poly->GetNumberOfPoints(), 3);
  EXPECT_EQ(poly->GetNumberOfVerts(), 3);
  double x[3];
  poly->GetPoint(1, x);
  EXPECT_DOUBLE_EQ(x[0], 4.0);
  ASSERT_NE(poly->GetPointData()->GetArray("seed_time"), nullptr);
  EXPECT_DOUBLE_EQ(poly->GetPointData()->GetArray("seed_time")->GetComponent(2, 0), 0.2);
  std::filesystem::remove_all(dir);
}

} // namespace
