// Fluid fields at cell centres as VTK ImageData (.vti on one rank, .pvti + pieces on several).
//
// With (a,b,c) a cyclic permutation of (x,y,z), e_a the unit index offset along a and w = C_fe u
// the edge vorticity (grid.hpp), the point values at cell (i,j,k) are
//   U_a = (u_a(i) + u_a(i + e_a)) / 2                                           (um/s)
//   W_a = (w_a(i) + w_a(i + e_b) + w_a(i + e_c) + w_a(i + e_b + e_c)) / 4       (1/s)
//   p   = p(i)                                                                   (g/(um s^2))
// i.e. the faces and edges around the cell centre, all indices periodic. Both averages reach
// diagonal neighbours (i + e_b + e_c) and every piece carries one extra point layer above its
// owned cells, so the ghosts come from DMDAs with the layout of grid.cell and a box stencil.
#include "io/fluid_output.hpp"

#include "io/write_file.hpp"

#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkMPI.h>
#include <vtkMPICommunicator.h>
#include <vtkMPIController.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkTrivialProducer.h>
#include <vtkXMLImageDataWriter.h>
#include <vtkXMLPImageDataWriter.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <system_error>

namespace flagella {

namespace {

// Unit offsets along each direction, in (i, j, k) order.
constexpr PetscInt unit[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

// Values per cell of the output: U (0-2), W (3-5), p (6).
constexpr PetscInt kVelocity = 0, kVorticity = 3, kPressure = 6, kFields = 7;

// A periodic DMDA with the parallel layout of grid.cell, `dof` values per point and a box
// stencil of width 1.
PetscErrorCode CreateBoxDA(const Grid &grid, PetscInt dof, DM *da) {
  PetscInt m[3];
  const PetscInt *l[3];

  PetscFunctionBeginUser;
  PetscCall(DMDAGetInfo(grid.cell, nullptr, nullptr, nullptr, nullptr, &m[0], &m[1], &m[2], nullptr,
                        nullptr, nullptr, nullptr, nullptr, nullptr));
  PetscCall(DMDAGetOwnershipRanges(grid.cell, &l[0], &l[1], &l[2]));
  PetscCall(DMDACreate3d(grid.comm, DM_BOUNDARY_PERIODIC, DM_BOUNDARY_PERIODIC,
                         DM_BOUNDARY_PERIODIC, DMDA_STENCIL_BOX, grid.n[0], grid.n[1], grid.n[2],
                         m[0], m[1], m[2], dof, 1, l[0], l[1], l[2], da));
  PetscCall(DMSetUp(*da));
  PetscFunctionReturn(0);
}

// U, W and p on the owned cells of `fields` (a global Vec of `box7`); u and w = C_fe u are
// ghosted through `box3`, which has the layout of grid.vec.
PetscErrorCode CellCentredFields(const Grid &grid, DM box3, DM box7, Vec u, Vec p, Vec fields) {
  Vec w, ul, wl;
  const PetscScalar ****ua, ****wa, ***pa = nullptr;
  PetscScalar ****f;

  PetscFunctionBeginUser;
  PetscCall(DMGetGlobalVector(grid.vec, &w));
  PetscCall(ApplyCurlFaceToEdge(grid, u, w));
  PetscCall(GridGetGhosted(box3, u, &ul));
  PetscCall(GridGetGhosted(box3, w, &wl));
  PetscCall(DMDAVecGetArrayDOFRead(box3, ul, &ua));
  PetscCall(DMDAVecGetArrayDOFRead(box3, wl, &wa));
  if (p) PetscCall(DMDAVecGetArrayRead(grid.cell, p, &pa));
  PetscCall(DMDAVecGetArrayDOF(box7, fields, &f));
  PetscCall(ForOwned(grid, [&](PetscInt i, PetscInt j, PetscInt k) {
    for (int a = 0; a < 3; ++a) {
      const auto &ea = unit[a], &eb = unit[(a + 1) % 3], &ec = unit[(a + 2) % 3];
      f[k][j][i][kVelocity + a] = (ua[k][j][i][a] + ua[k + ea[2]][j + ea[1]][i + ea[0]][a]) / 2;
      f[k][j][i][kVorticity + a] =
          (wa[k][j][i][a] + wa[k + eb[2]][j + eb[1]][i + eb[0]][a] +
           wa[k + ec[2]][j + ec[1]][i + ec[0]][a] +
           wa[k + eb[2] + ec[2]][j + eb[1] + ec[1]][i + eb[0] + ec[0]][a]) /
          4;
    }
    f[k][j][i][kPressure] = pa ? pa[k][j][i] : 0;
  }));
  PetscCall(DMDAVecRestoreArrayDOF(box7, fields, &f));
  if (p) PetscCall(DMDAVecRestoreArrayRead(grid.cell, p, &pa));
  PetscCall(DMDAVecRestoreArrayDOFRead(box3, wl, &wa));
  PetscCall(DMDAVecRestoreArrayDOFRead(box3, ul, &ua));
  PetscCall(DMRestoreLocalVector(box3, &wl));
  PetscCall(DMRestoreLocalVector(box3, &ul));
  PetscCall(DMRestoreGlobalVector(grid.vec, &w));
  PetscFunctionReturn(0);
}

// This rank's piece: its owned cells and the layer above them (from the ghosted `fields_local`
// of `box7`), except in a direction where it owns the last cells, as the image is not periodic.
PetscErrorCode FillPiece(const Grid &grid, DM box7, Vec fields_local, bool with_pressure,
                         vtkImageData *image) {
  int extent[6];
  const PetscScalar ****f;

  PetscFunctionBeginUser;
  for (int d = 0; d < 3; ++d) {
    extent[2 * d] = (int)grid.start[d];
    extent[2 * d + 1] = (int)std::min(grid.start[d] + grid.size[d], grid.n[d] - 1);
  }
  image->SetExtent(extent);
  image->SetOrigin(grid.h / 2, grid.h / 2, grid.h / 2);
  image->SetSpacing(grid.h, grid.h, grid.h);
  const vtkIdType count = image->GetNumberOfPoints();
  auto add = [&](const char *name, int components) {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name);
    a->SetNumberOfComponents(components);
    a->SetNumberOfTuples(count);
    image->GetPointData()->AddArray(a);
    return a.GetPointer();
  };
  vtkDoubleArray *velocity = add("velocity", 3), *vorticity = add("vorticity", 3);
  vtkDoubleArray *pressure = with_pressure ? add("pressure", 1) : nullptr;

  PetscCall(DMDAVecGetArrayDOFRead(box7, fields_local, &f));
  vtkIdType id = 0; // VTK orders points with x fastest
  for (int k = extent[4]; k <= extent[5]; ++k)
    for (int j = extent[2]; j <= extent[3]; ++j)
      for (int i = extent[0]; i <= extent[1]; ++i, ++id) {
        const PetscScalar *v = f[k][j][i];
        velocity->SetTuple(id, v + kVelocity);
        vorticity->SetTuple(id, v + kVorticity);
        if (pressure) pressure->SetValue(id, v[kPressure]);
      }
  PetscCall(DMDAVecRestoreArrayDOFRead(box7, fields_local, &f));
  PetscFunctionReturn(0);
}

bool MoveInto(const std::string &from, const std::string &to) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (!ec) return true;
  std::filesystem::remove(from, ec);
  return false;
}

// `ok` becomes true on every rank only when it is true on all of them.
PetscErrorCode AllAgree(MPI_Comm comm, int *ok) {
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, ok, 1, MPI_INT, MPI_MIN, comm));
  PetscFunctionReturn(0);
}

// Into a string written whole (write_file.hpp): VTK's writer does not notice a write that
// fails when the file is closed.
PetscErrorCode WriteSerial(const Grid &grid, vtkImageData *image, const std::string &dir,
                           const std::string &file) {
  const std::string path = dir + "/" + file;

  PetscFunctionBeginUser;
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->WriteToOutputStringOn();
  writer->SetInputData(image);
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  const bool ok = writer->Write() == 1 && WriteFileWhole(path, writer->GetOutputString());
  PetscCheck(ok, grid.comm, PETSC_ERR_FILE_WRITE, "%s", WriteFailure(path, errno).c_str());
  PetscFunctionReturn(0);
}

// vtkXMLPImageDataWriter, one piece per rank, gathers the pieces' extents over an MPI controller
// on grid.comm and writes the summary on rank 0 after every piece is written. It names the
// pieces after the summary (<base>_<piece>.vti, listed relative to it), so everything is written
// into the staging directory dir/<basename>.tmp and then moved into `dir`, the summary last.
PetscErrorCode WriteParallel(const Grid &grid, vtkImageData *image, const std::string &dir,
                             const std::string &basename, const std::string &file) {
  PetscMPIInt rank, size;
  const std::string stage = dir + "/" + basename + ".tmp";

  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(grid.comm, &rank));
  PetscCallMPI(MPI_Comm_size(grid.comm, &size));
  const std::string own_piece = basename + "_" + std::to_string(rank) + ".vti";
  int ok = 1;
  if (rank == 0) {
    std::error_code ec;
    std::filesystem::create_directories(stage, ec);
    ok = !ec;
  }
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, grid.comm));
  PetscCheck(ok, grid.comm, PETSC_ERR_FILE_OPEN, "WriteFluidFields: could not create %s",
             stage.c_str());

  MPI_Comm comm = grid.comm;
  vtkMPICommunicatorOpaqueComm opaque(&comm);
  vtkNew<vtkMPICommunicator> communicator;
  communicator->InitializeExternal(&opaque);
  vtkNew<vtkMPIController> controller;
  controller->SetCommunicator(communicator);

  vtkNew<vtkTrivialProducer> producer;
  producer->SetOutput(image);
  producer->SetWholeExtent(0, (int)grid.n[0] - 1, 0, (int)grid.n[1] - 1, 0, (int)grid.n[2] - 1);
  vtkNew<vtkXMLPImageDataWriter> writer;
  writer->SetController(controller);
  writer->SetInputConnection(producer->GetOutputPort());
  writer->SetFileName((stage + "/" + file).c_str());
  writer->SetNumberOfPieces(size);
  writer->SetStartPiece(rank);
  writer->SetEndPiece(rank);
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  ok = writer->Write() == 1 && writer->GetErrorCode() == 0;

  std::error_code ec;
  PetscCall(AllAgree(grid.comm, &ok));
  if (ok)
    ok = MoveInto(stage + "/" + own_piece, dir + "/" + own_piece);
  else
    std::filesystem::remove(stage + "/" + own_piece, ec);
  PetscCall(AllAgree(grid.comm, &ok));
  if (rank == 0) {
    if (ok) ok = MoveInto(stage + "/" + file, dir + "/" + file);
    std::filesystem::remove(stage + "/" + file, ec);
    std::filesystem::remove(stage, ec);
  }
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, grid.comm));
  PetscCheck(ok, grid.comm, PETSC_ERR_FILE_WRITE,
             "WriteFluidFields: could not write %s/%s and its pieces", dir.c_str(), file.c_str());
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode WriteFluidFields(const Grid &grid, Vec u, Vec p, const std::string &dir,
                                const std::string &basename, std::string *written_file) {
  PetscMPIInt size;
  DM box3, box7;
  Vec fields, fields_local;

  PetscFunctionBeginUser;
  PetscCheck(u, grid.comm, PETSC_ERR_ARG_NULL, "WriteFluidFields: the velocity u is required");
  PetscCallMPI(MPI_Comm_size(grid.comm, &size));
  PetscCall(CreateBoxDA(grid, 3, &box3));
  PetscCall(DMDACreateCompatibleDMDA(box3, kFields, &box7));
  PetscCall(DMGetGlobalVector(box7, &fields));
  PetscCall(CellCentredFields(grid, box3, box7, u, p, fields));
  PetscCall(GridGetGhosted(box7, fields, &fields_local));
  vtkNew<vtkImageData> image;
  PetscCall(FillPiece(grid, box7, fields_local, p != nullptr, image));
  PetscCall(DMRestoreLocalVector(box7, &fields_local));
  PetscCall(DMRestoreGlobalVector(box7, &fields));
  PetscCall(DMDestroy(&box7));
  PetscCall(DMDestroy(&box3));

  const std::string file = basename + (size == 1 ? ".vti" : ".pvti");
  if (size == 1)
    PetscCall(WriteSerial(grid, image, dir, file));
  else
    PetscCall(WriteParallel(grid, image, dir, basename, file));
  if (written_file) *written_file = file;
  PetscFunctionReturn(0);
}

} // namespace flagella
