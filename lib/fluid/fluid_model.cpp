// The Stokes and Navier-Stokes models behind the FluidModel interface (fluid_model.hpp).
#include "fluid/fluid_model.hpp"

#include <cmath>

namespace flagella {

namespace {

class StokesModel final : public FluidModel {
public:
  PetscErrorCode Create(const Grid &grid, const FluidParams &params) {
    PetscFunctionBeginUser;
    PetscCall(solver_.Create(grid, params));
    PetscCall(DMCreateGlobalVector(grid.cell, &p_));
    PetscFunctionReturn(0);
  }
  PetscErrorCode Velocity(Vec f, PetscReal, Vec u) override {
    PetscFunctionBeginUser;
    PetscCall(solver_.Solve(f, u));
    f_ = f;
    p_current_ = false;
    PetscFunctionReturn(0);
  }
  // Computed once per solve, from its force f (the coupling's body force, unchanged until the
  // next solve); zero before the first.
  PetscErrorCode Pressure(Vec *p) override {
    PetscFunctionBeginUser;
    if (f_ && !p_current_) PetscCall(solver_.Pressure(f_, p_));
    p_current_ = true;
    *p = p_;
    PetscFunctionReturn(0);
  }
  bool Instantaneous() const override { return true; }
  PetscErrorCode ResetInitialGuess() override { return solver_.ResetInitialGuess(); }
  PetscErrorCode Destroy() override {
    PetscFunctionBeginUser;
    PetscCall(solver_.Destroy());
    PetscCall(VecDestroy(&p_));
    PetscFunctionReturn(0);
  }

private:
  StokesSolver solver_;
  Vec p_ = nullptr;
  Vec f_ = nullptr;        // the force of the last solve (not owned)
  bool p_current_ = false; // p_ is the pressure of f_
};

class NavierStokesModel final : public FluidModel {
public:
  PetscErrorCode Create(const Grid &grid, const FluidParams &params, PetscReal dt) {
    return stepper_.Create(grid, params, dt);
  }
  PetscErrorCode Velocity(Vec f, PetscReal dt, Vec u) override {
    PetscFunctionBeginUser;
    PetscCheck(std::abs(dt - stepper_.TimeStep()) <= 1e-9 * dt, PETSC_COMM_SELF,
               PETSC_ERR_ARG_INCOMP,
               "-fluid_model navier_stokes steps with the fixed -ts_dt %.17g, asked for %.17g",
               (double)stepper_.TimeStep(), (double)dt);
    PetscCall(stepper_.Step(f));
    PetscCall(VecCopy(stepper_.Velocity(), u));
    PetscFunctionReturn(0);
  }
  bool Instantaneous() const override { return false; }
  Vec StateVelocity() const override { return stepper_.Velocity(); }
  // The paper's scheme: forward Euler with the fluid's fixed step inside the right-hand side.
  PetscErrorCode CheckTimeStepper(TS ts) override {
    TSType type;
    TSAdapt adapt;
    TSAdaptType adapt_type;
    PetscBool euler, fixed;
    PetscFunctionBeginUser;
    PetscCall(TSGetType(ts, &type));
    PetscCall(PetscStrcmp(type, TSEULER, &euler));
    PetscCall(TSGetAdapt(ts, &adapt));
    PetscCall(TSAdaptGetType(adapt, &adapt_type));
    PetscCall(PetscStrcmp(adapt_type, TSADAPTNONE, &fixed));
    PetscCheck(euler && fixed, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_INCOMP,
               "-fluid_model navier_stokes runs the paper's scheme: it needs -ts_type euler "
               "with a fixed step, got -ts_type %s with -ts_adapt_type %s",
               type, adapt_type);
    // Every step has the fluid's fixed dt: the last one steps over -ts_max_time.
    PetscCall(TSSetExactFinalTime(ts, TS_EXACTFINALTIME_STEPOVER));
    PetscFunctionReturn(0);
  }
  PetscErrorCode Destroy() override { return stepper_.Destroy(); }

private:
  NavierStokes stepper_;
};

} // namespace

PetscErrorCode StokesModelCreate(const Grid &grid, const FluidParams &params,
                                 std::unique_ptr<FluidModel> &model) {
  auto m = std::make_unique<StokesModel>();
  PetscFunctionBeginUser;
  PetscCall(m->Create(grid, params));
  model = std::move(m);
  PetscFunctionReturn(0);
}

PetscErrorCode NavierStokesModelCreate(const Grid &grid, const FluidParams &params, PetscReal dt,
                                       std::unique_ptr<FluidModel> &model) {
  auto m = std::make_unique<NavierStokesModel>();
  PetscFunctionBeginUser;
  PetscCall(m->Create(grid, params, dt));
  model = std::move(m);
  PetscFunctionReturn(0);
}

PetscErrorCode FluidModelCreate(const Grid &grid, const FluidParams &params, PetscReal dt,
                                std::unique_ptr<FluidModel> &model) {
  PetscFunctionBeginUser;
  PetscCheck(params.model != FLUID_MODEL_NONE, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
             "-fluid_model none has no fluid to create");
  if (params.model == FLUID_MODEL_STOKES)
    PetscCall(StokesModelCreate(grid, params, model));
  else
    PetscCall(NavierStokesModelCreate(grid, params, dt, model));
  PetscFunctionReturn(0);
}

} // namespace flagella
