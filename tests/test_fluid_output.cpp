// Fluid output read back through VTK's own readers (vtkXMLImageDataReader on one rank,
// vtkXMLPImageDataReader on rank 0 of several): the image of cell centres (dimensions N, origin
// h/2, spacing h), the arrays velocity, vorticity, pressure, and their values at every point
//   - for u = (sin(2 pi y/L_y), 0, 0) against the closed forms U = u(y_c) and
//     W = (0, 0, -sin(2 pi h/L_y)/h cos(2 pi y_c/L_y)) (the backward difference of u_x on the
//     z-edges, averaged over the edges j and j+1);
//   - for a general smooth field against face averages and the edge curl averaged over the four
//     edges around each cell, both evaluated here from the formula, independently of the DMDA.
// Runs on any number of ranks; with several, the pieces meet on shared point planes.
#include "io/fluid_output.hpp"

#include <gtest/gtest.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLPImageDataReader.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

using namespace flagella;

namespace {

// A PETSc or flagella call that must succeed: ASSERT where the function may return early,
// EXPECT in functions that return a value.
#define PETSC_OK(call) ASSERT_EQ((call), 0)
#define PETSC_EXPECT_OK(call) EXPECT_EQ((call), 0)

using Vec3 = std::array<PetscReal, 3>;
using VectorField = std::function<Vec3(const Vec3 &)>;
using ScalarField = std::function<PetscReal(const Vec3 &)>;

constexpr PetscInt unit[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
const PetscReal two_pi = 2 * M_PI;

struct FluidOutputFixture : ::testing::Test {
  Grid grid;
  PetscMPIInt rank = 0, size = 1;
  std::string dir;

  void SetUp() override {
    // Unequal counts with one spacing h = 0.5: index order and extents must not assume a cube.
    ASSERT_EQ(GridCreate(PETSC_COMM_WORLD, {8, 6, 10}, {4.0, 3.0, 5.0}, grid), 0);
    MPI_Comm_rank(grid.comm, &rank);
    MPI_Comm_size(grid.comm, &size);
    char name[] = "/tmp/flagella_fluid_XXXXXX";
    if (rank == 0) {
      EXPECT_NE(mkdtemp(name), nullptr);
    }
    MPI_Bcast(name, sizeof(name), MPI_CHAR, 0, grid.comm);
    dir = name;
  }
  void TearDown() override {
    MPI_Barrier(grid.comm);
    if (rank == 0) std::filesystem::remove_all(dir);
    PETSC_OK(GridDestroy(grid));
  }

  // u at the faces: component c of face (i,j,k) is f(x)_c at that face.
  Vec Faces(const VectorField &f) {
    Vec u;
    PetscScalar ****a;
    PETSC_EXPECT_OK(DMCreateGlobalVector(grid.vec, &u));
    PETSC_EXPECT_OK(DMDAVecGetArrayDOF(grid.vec, u, &a));
    PETSC_EXPECT_OK(ForOwned(grid, [&](PetscInt i, PetscInt j, PetscInt k) {
      for (int c = 0; c < 3; ++c)
        a[k][j][i][c] = f(GridPoint(grid, Staggering::Face, c, i, j, k))[c];
    }));
    PETSC_EXPECT_OK(DMDAVecRestoreArrayDOF(grid.vec, u, &a));
    return u;
  }
  Vec Cells(const ScalarField &f) {
    Vec p;
    PetscScalar ***a;
    PETSC_EXPECT_OK(DMCreateGlobalVector(grid.cell, &p));
    PETSC_EXPECT_OK(DMDAVecGetArray(grid.cell, p, &a));
    PETSC_EXPECT_OK(ForOwned(grid, [&](PetscInt i, PetscInt j, PetscInt k) {
      a[k][j][i] = f(GridPoint(grid, Staggering::Cell, 0, i, j, k));
    }));
    PETSC_EXPECT_OK(DMDAVecRestoreArray(grid.cell, p, &a));
    return p;
  }

  // Writes, checks the files on disk, and reads the dataset back on rank 0 (nullptr elsewhere).
  vtkSmartPointer<vtkImageData> WriteAndRead(Vec u, Vec p) {
    std::string written;
    EXPECT_EQ(WriteFluidFields(grid, u, p, dir, "fluid_7", &written), 0);
    if (rank != 0) return nullptr;
    const std::string path = dir + "/" + written;
    EXPECT_EQ(written, size == 1 ? "fluid_7.vti" : "fluid_7.pvti");
    EXPECT_TRUE(std::filesystem::exists(path));
    int files = 0;
    for (const auto &entry : std::filesystem::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      EXPECT_EQ(name.find("tmp"), std::string::npos) << "left over: " << name;
      ++files;
    }
    EXPECT_EQ(files, size == 1 ? 1 : 1 + size); // the summary and one piece per rank
    vtkSmartPointer<vtkImageData> image;
    if (size == 1) {
      vtkNew<vtkXMLImageDataReader> reader;
      reader->SetFileName(path.c_str());
      reader->Update();
      image = reader->GetOutput();
    } else {
      vtkNew<vtkXMLPImageDataReader> reader;
      reader->SetFileName(path.c_str());
      reader->Update();
      image = reader->GetOutput();
    }
    int dims[3];
    double origin[3], spacing[3];
    image->GetDimensions(dims);
    image->GetOrigin(origin);
    image->GetSpacing(spacing);
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(dims[d], grid.n[d]);
      EXPECT_NEAR(origin[d], grid.h / 2, 1e-14);
      EXPECT_NEAR(spacing[d], grid.h, 1e-14);
    }
    return image;
  }

  // Compares array `name` at every point of `image` with expected(i, j, k).
  void ExpectArray(vtkImageData *image, const char *name,
                   const std::function<Vec3(PetscInt, PetscInt, PetscInt)> &expected,
                   int components, PetscReal tol) {
    vtkDataArray *a = image->GetPointData()->GetArray(name);
    ASSERT_NE(a, nullptr) << "no point array " << name;
    ASSERT_EQ(a->GetNumberOfComponents(), components) << name;
    ASSERT_EQ(a->GetNumberOfTuples(), grid.total_cells()) << name;
    int bad = 0;
    for (int k = 0; k < grid.n[2]; ++k)
      for (int j = 0; j < grid.n[1]; ++j)
        for (int i = 0; i < grid.n[0]; ++i) {
          int ijk[3] = {i, j, k};
          const vtkIdType id = image->ComputePointId(ijk);
          const Vec3 e = expected(i, j, k);
          for (int c = 0; c < components; ++c)
            if (!(std::abs(a->GetComponent(id, c) - e[c]) <= tol) && bad++ < 5)
              ADD_FAILURE() << name << "[" << c << "] at cell (" << i << "," << j << "," << k
                            << "): got " << a->GetComponent(id, c) << ", expected " << e[c];
        }
    EXPECT_EQ(bad, 0) << name;
  }
};

TEST_F(FluidOutputFixture, ShearWaveMatchesClosedForm) {
  const PetscReal Ly = grid.length[1], h = grid.h;
  Vec u = Faces([&](const Vec3 &x) { return Vec3{std::sin(two_pi * x[1] / Ly), 0, 0}; });
  vtkSmartPointer<vtkImageData> image = WriteAndRead(u, nullptr);
  if (image) {
    EXPECT_EQ(image->GetPointData()->GetArray("pressure"), nullptr);
    auto yc = [&](PetscInt j) { return (j + 0.5) * h; };
    ExpectArray(
        image, "velocity",
        [&](PetscInt, PetscInt j, PetscInt) {
          return Vec3{std::sin(two_pi * yc(j) / Ly), 0, 0};
        },
        3, 1e-13);
    ExpectArray(
        image, "vorticity",
        [&](PetscInt, PetscInt j, PetscInt) {
          return Vec3{0, 0, -std::sin(two_pi * h / Ly) / h * std::cos(two_pi * yc(j) / Ly)};
        },
        3, 1e-12);
  }
  PETSC_OK(VecDestroy(&u));
}

TEST_F(FluidOutputFixture, GeneralFieldMatchesAveragedStencils) {
  const Vec3 k0 = {two_pi / grid.length[0], two_pi / grid.length[1], two_pi / grid.length[2]};
  const VectorField f = [&](const Vec3 &x) {
    return Vec3{std::sin(k0[1] * x[1]) + 0.5 * std::cos(k0[0] * x[0]) * std::sin(k0[2] * x[2]),
                std::cos(k0[2] * x[2]) * std::sin(k0[0] * x[0]) + 0.2 * std::cos(k0[1] * x[1]),
                std::sin(k0[0] * x[0] + k0[1] * x[1]) + 0.25 * std::cos(2 * k0[2] * x[2])};
  };
  const ScalarField pf = [&](const Vec3 &x) {
    return 2 + std::cos(k0[0] * x[0]) * std::sin(k0[2] * x[2]) + 0.1 * x[1];
  };
  Vec u = Faces(f), p = Cells(pf);
  vtkSmartPointer<vtkImageData> image = WriteAndRead(u, p);
  if (image) {
    // f is periodic, so the face value at any (unwrapped) index is f at GridPoint.
    auto face = [&](int c, PetscInt i, PetscInt j, PetscInt k) {
      return f(GridPoint(grid, Staggering::Face, c, i, j, k))[c];
    };
    // (C_fe u)_a on edge (i,j,k): d_b^- u_c - d_c^- u_b.
    auto curl = [&](int a, PetscInt i, PetscInt j, PetscInt k) {
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      const auto &eb = unit[b], &ec = unit[c];
      return (face(c, i, j, k) - face(c, i - eb[0], j - eb[1], k - eb[2]) - face(b, i, j, k) +
              face(b, i - ec[0], j - ec[1], k - ec[2])) /
             grid.h;
    };
    ExpectArray(
        image, "velocity",
        [&](PetscInt i, PetscInt j, PetscInt k) {
          Vec3 v;
          for (int c = 0; c < 3; ++c)
            v[c] = (face(c, i, j, k) + face(c, i + unit[c][0], j + unit[c][1], k + unit[c][2])) / 2;
          return v;
        },
        3, 1e-13);
    ExpectArray(
        image, "vorticity",
        [&](PetscInt i, PetscInt j, PetscInt k) {
          Vec3 w;
          for (int a = 0; a < 3; ++a) {
            const auto &eb = unit[(a + 1) % 3], &ec = unit[(a + 2) % 3];
            w[a] = (curl(a, i, j, k) + curl(a, i + eb[0], j + eb[1], k + eb[2]) +
                    curl(a, i + ec[0], j + ec[1], k + ec[2]) +
                    curl(a, i + eb[0] + ec[0], j + eb[1] + ec[1], k + eb[2] + ec[2])) /
                   4;
          }
          return w;
        },
        3, 1e-12);
    ExpectArray(
        image, "pressure",
        [&](PetscInt i, PetscInt j, PetscInt k) {
          return Vec3{pf(GridPoint(grid, Staggering::Cell, 0, i, j, k)), 0, 0};
        },
        1, 1e-14);
  }
  PETSC_OK(VecDestroy(&u));
  PETSC_OK(VecDestroy(&p));
}

} // namespace
