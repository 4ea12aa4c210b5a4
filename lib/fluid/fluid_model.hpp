// The fluid model behind one interface (-fluid_model stokes|navier_stokes): the velocity the
// fluid takes under a body force, whatever the equations and their solver (fluid.hpp).
#pragma once

#include "fluid/fluid.hpp"

#include <petscts.h>

#include <memory>

namespace flagella {

class FluidModel {
public:
  virtual ~FluidModel() = default;
  // Face velocity u due to the body force f (mean zero) held over [t, t + dt]. Stokes solves
  // instantaneously and ignores dt; Navier-Stokes advances its own velocity by dt.
  virtual PetscErrorCode Velocity(Vec f, PetscReal dt, Vec u) = 0;
  // Whether u depends on the force of the moment alone (Stokes): the rods' motion is then an
  // ODE whose right-hand side can be split and whose local mobilities can be measured.
  virtual bool Instantaneous() const = 0;
  // The velocity the model carries from step to step (Navier-Stokes), or null (Stokes).
  virtual Vec StateVelocity() const { return nullptr; }
  // The pressure of the last Velocity call (on grid.cell), computed when asked; null for a
  // model without one.
  virtual PetscErrorCode Pressure(Vec *p) {
    *p = nullptr;
    return 0;
  }
  // Refuses a time stepper the model cannot advance with (an error names the options), and
  // sets what the model needs of it.
  virtual PetscErrorCode CheckTimeStepper(TS) { return 0; }
  // Forget the warm start of iterative solves (for a solve unrelated to the previous one).
  virtual PetscErrorCode ResetInitialGuess() { return 0; }
  virtual PetscErrorCode Destroy() = 0;
};

PetscErrorCode StokesModelCreate(const Grid &grid, const FluidParams &params,
                                 std::unique_ptr<FluidModel> &model);
// dt: the fixed step of the model's own time stepping.
PetscErrorCode NavierStokesModelCreate(const Grid &grid, const FluidParams &params, PetscReal dt,
                                       std::unique_ptr<FluidModel> &model);
// The model params.model names (not FLUID_MODEL_NONE); dt as for NavierStokesModelCreate.
PetscErrorCode FluidModelCreate(const Grid &grid, const FluidParams &params, PetscReal dt,
                                std::unique_ptr<FluidModel> &model);

} // namespace flagella
