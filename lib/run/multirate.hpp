// -ts_type mri: a multirate step for the split G = L + (G - L) of implicit_split.hpp. The slow
// part E = G - L (the hydrodynamic interaction beyond the local and near field: one fluid solve)
// is evaluated twice per step; the fast part L (each node under its own loads through the slip
// and the local mobility, the contacts between rods through the slip and the near field) is
// integrated in -ts_mri_substeps steps of an inner TS (options prefix -mri_, by default rosw 2m)
// under E frozen in time:
//   Y* = fast solve of y' = L(t, y) + E_0 from (t_n, Y_n) over dt, with E_0 = E(t_n, Y_n);
//   Y_{n+1} = fast solve of y' = L(t, y) + E_0 + (t - t_n)/dt (E_1 - E_0) from (t_n, Y_n),
//             with E_1 = E(t_n + dt, Y*).
// The forcing of the second solve matches E along the solution to O(dt^2): a multirate
// infinitesimal step of the MRI-GARK kind (c_2 = 1), second order in dt where E has no stiff
// modes. Here E keeps the node-scale response that L's line mobility gets wrong (twice it, by
// -ib_local_mobility_scale), which lowers the observed order to 1.4-1.6 and leaves a bias in the
// node-scale strain (SPEED_ACCURACY.md section 5). Contacts that open and close within a step
// are resolved at the substep, while the fluid is solved twice per step. The inner TS calls the
// outer one's IFunction and IJacobian (ImplicitSplit), so it sees its own substep;
// -ts_mri_jacobian_lag k evaluates the Jacobian every k substeps (and at the start of each fast
// solve) and reuses its factorization in between: cheaper, but pairs that come into contact in
// between meet the repulsion explicitly. Fixed steps only: -ts_adapt_type none.
//
// The type is registered with PETSc's TSRegister; a TS type is implemented through PETSc's
// private TS header, as PETSc's own types are.
#pragma once

#include <petscts.h>

namespace flagella {

// Registers -ts_type mri (again: no change). Call before TSSetFromOptions.
PetscErrorCode MultirateRegister();

// Refuses a TS of type mri with adaptive steps (other types pass). Call after TSSetFromOptions.
PetscErrorCode MultirateCheck(TS ts);

// The inner TS of a TS of type mri; null for other types (and before TSSetFromOptions).
PetscErrorCode MultirateGetFastTS(TS ts, TS *fast);

} // namespace flagella
