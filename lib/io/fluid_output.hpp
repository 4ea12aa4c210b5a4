// ParaView output of the fluid fields at one time: VTK ImageData whose points are the cell
// centres ((i+1/2)h, (j+1/2)h, (k+1/2)h), i.e. origin (h/2, h/2, h/2), spacing h and
// dimensions N_x x N_y x N_z, with the point arrays
//   velocity  (um/s)       U_a(i) = (u_a(i) + u_a(i + e_a)) / 2                 (faces -> cells)
//   vorticity (1/s)        W_a(i) = (w_a(i) + w_a(i + e_b) + w_a(i + e_c) + w_a(i + e_b + e_c))/4
//                          with w = C_fe u                                      (edges -> cells)
//   pressure  (g/(um s^2)) the cell values, when given
// with (a,b,c) a cyclic permutation of (x,y,z) and indices periodic (grid.hpp). The image
// itself is not periodic: it stops at the last cell centre, so the plane x = L is not repeated.
#pragma once

#include "grid/grid.hpp"

#include <string>

namespace flagella {

// Writes the fields of `u` (faces, a global Vec of grid.vec) and of `p` (cells, a global Vec of
// grid.cell, or nullptr for no pressure) into the existing directory `dir`. Collective on
// grid.comm.
//   One rank:      dir/basename.vti (binary appended, vtkXMLImageDataWriter).
//   Several ranks: dir/basename_<rank>.vti, one piece per rank (its owned cells plus one point
//                  layer above, so neighbouring pieces share a plane of points and ParaView
//                  interpolates across them), and the summary dir/basename.pvti, both through
//                  vtkXMLPImageDataWriter.
// Every file is written under a temporary name and renamed into place, the summary last, so a
// reader never sees a partial dataset. `written_file` receives the name, relative to `dir`, to
// list in a .pvd series (basename.vti or basename.pvti).
PetscErrorCode WriteFluidFields(const Grid &grid, Vec u, Vec p, const std::string &dir,
                                const std::string &basename, std::string *written_file);

} // namespace flagella
