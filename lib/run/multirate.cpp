// -ts_type mri: the multirate step of the split (multirate.hpp).
#include "run/multirate.hpp"

#include <petsc/private/tsimpl.h>

namespace flagella {

namespace {

const char kTypeName[] = "mri";

struct Multirate {
  TS fast = nullptr;
  PetscInt substeps = 8;
  // The fast system's IJacobian (ImplicitSplit), called every jacobian_lag inner steps of a
  // fast solve; in between the factored matrix is reused (the substep, so the shift, is fixed).
  TSIJacobian ijacobian = nullptr;
  void *ijacobian_ctx = nullptr;
  PetscInt jacobian_lag = 1, inner_steps = 0;
  PetscReal last_shift = 0;
  // The slow rates at the step's start and at its predicted end, and the fast solves' state.
  Vec E0 = nullptr, E1 = nullptr, Y = nullptr;
  PetscReal t0 = 0, dt = 0;
  bool corrector = false; // the second fast solve: the forcing goes from E0 to E1
};

Multirate *Data(TS ts) {
  return static_cast<Multirate *>(ts->data);
}

// The frozen slow part: E0, or in the corrector E0 + (t - t0)/dt (E1 - E0).
PetscErrorCode FastRHS(TS, PetscReal t, Vec, Vec F, void *ctx) {
  auto *m = static_cast<Multirate *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(VecCopy(m->E0, F));
  if (m->corrector) {
    const PetscReal w = (t - m->t0) / m->dt;
    PetscCall(VecAXPBY(F, w, 1 - w, m->E1));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FastIJacobian(TS ts, PetscReal t, Vec Y, Vec Ydot, PetscReal shift, Mat A, Mat B,
                             void *ctx) {
  auto *m = static_cast<Multirate *>(ctx);
  PetscFunctionBeginUser;
  if (m->inner_steps % m->jacobian_lag == 0 || shift != m->last_shift)
    PetscCall(m->ijacobian(ts, t, Y, Ydot, shift, A, B, m->ijacobian_ctx));
  m->last_shift = shift;
  ++m->inner_steps;
  PetscFunctionReturn(0);
}

// Integrates the fast system from (t0, Y) to t0 + dt in place; *ok is false if the inner TS
// failed.
PetscErrorCode FastSolve(Multirate *m, Vec Y, PetscBool *ok) {
  TSConvergedReason reason;
  PetscFunctionBeginUser;
  PetscCall(TSSetTime(m->fast, m->t0));
  PetscCall(TSSetStepNumber(m->fast, 0));
  PetscCall(TSSetMaxTime(m->fast, m->t0 + m->dt));
  PetscCall(TSSetTimeStep(m->fast, m->dt / m->substeps));
  m->inner_steps = 0;
  PetscCall(TSSolve(m->fast, Y));
  PetscCall(TSGetConvergedReason(m->fast, &reason));
  *ok = reason > 0 ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode TSStep_MRI(TS ts) {
  Multirate *m = Data(ts);
  PetscBool ok, accept = PETSC_TRUE;
  PetscReal next_dt = ts->time_step;
  PetscFunctionBeginUser;
  m->t0 = ts->ptime;
  m->dt = ts->time_step;
  PetscCall(TSComputeRHSFunction(ts, m->t0, ts->vec_sol, m->E0));
  m->corrector = false;
  PetscCall(VecCopy(ts->vec_sol, m->Y));
  PetscCall(FastSolve(m, m->Y, &ok));
  if (ok) {
    PetscCall(TSComputeRHSFunction(ts, m->t0 + m->dt, m->Y, m->E1));
    m->corrector = true;
    PetscCall(VecCopy(ts->vec_sol, m->Y));
    PetscCall(FastSolve(m, m->Y, &ok));
  }
  if (!ok) {
    ts->reason = TS_DIVERGED_STEP_REJECTED;
    PetscFunctionReturn(0);
  }
  PetscCall(TSAdaptChoose(ts->adapt, ts, ts->time_step, nullptr, &next_dt, &accept));
  PetscCall(VecCopy(m->Y, ts->vec_sol));
  ts->ptime += ts->time_step;
  ts->time_step = next_dt;
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetUp_MRI(TS ts) {
  Multirate *m = Data(ts);
  TSIFunction ifunction;
  void *ictx;
  Mat A, B;
  PetscFunctionBeginUser;
  PetscCall(TSGetIFunction(ts, nullptr, &ifunction, &ictx));
  PetscCall(TSGetIJacobian(ts, &A, &B, &m->ijacobian, &m->ijacobian_ctx));
  PetscCheck(ifunction && m->ijacobian, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_WRONGSTATE,
             "-ts_type mri needs the implicit part of the split (an IFunction and IJacobian)");
  PetscCall(TSSetIFunction(m->fast, nullptr, ifunction, ictx));
  PetscCall(TSSetIJacobian(m->fast, A, B, FastIJacobian, m));
  PetscCall(TSSetRHSFunction(m->fast, nullptr, FastRHS, m));
  PetscCall(VecDuplicate(ts->vec_sol, &m->E0));
  PetscCall(VecDuplicate(ts->vec_sol, &m->E1));
  PetscCall(VecDuplicate(ts->vec_sol, &m->Y));
  PetscFunctionReturn(0);
}

// The inner TS: rosw 2m at fixed substeps, LU ordered by minimum degree (as the outer TS),
// unless its options (-mri_ts_type, ...) say otherwise.
PetscErrorCode CreateFast(TS ts, Multirate *m) {
  const char *prefix;
  SNES snes;
  KSP ksp;
  PC pc;
  TSAdapt adapt;
  PetscFunctionBeginUser;
  PetscCall(TSCreate(PetscObjectComm((PetscObject)ts), &m->fast));
  PetscCall(TSGetOptionsPrefix(ts, &prefix));
  PetscCall(TSSetOptionsPrefix(m->fast, prefix));
  PetscCall(TSAppendOptionsPrefix(m->fast, "mri_"));
  PetscCall(TSSetProblemType(m->fast, TS_NONLINEAR));
  PetscCall(TSSetType(m->fast, TSROSW));
  PetscCall(TSRosWSetType(m->fast, TSROSW2M));
  PetscCall(TSSetExactFinalTime(m->fast, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetMaxSteps(m->fast, PETSC_MAX_INT));
  PetscCall(TSGetAdapt(m->fast, &adapt));
  PetscCall(TSAdaptSetType(adapt, TSADAPTNONE));
  PetscCall(TSGetSNES(m->fast, &snes));
  PetscCall(SNESGetKSP(snes, &ksp));
  PetscCall(KSPSetType(ksp, KSPPREONLY)); // LU of the system matrix, exact
  PetscCall(KSPGetPC(ksp, &pc));
  PetscCall(PCSetType(pc, PCLU));
  PetscCall(PCFactorSetMatOrderingType(pc, MATORDERINGAMD));
  PetscCall(TSSetErrorIfStepFails(m->fast, PETSC_FALSE));
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetFromOptions_MRI(TS ts, PetscOptionItems *PetscOptionsObject) {
  Multirate *m = Data(ts);
  PetscFunctionBeginUser;
  PetscOptionsHeadBegin(PetscOptionsObject, "Multirate step (-ts_type mri)");
  PetscCall(PetscOptionsInt("-ts_mri_substeps",
                            "Steps of the inner TS (-mri_ts_type) per step of the slow part",
                            "TSMRI", m->substeps, &m->substeps, nullptr));
  PetscCall(PetscOptionsInt("-ts_mri_jacobian_lag",
                            "Inner steps between evaluations of the fast system's Jacobian "
                            "(each fast solve starts with one)",
                            "TSMRI", m->jacobian_lag, &m->jacobian_lag, nullptr));
  PetscOptionsHeadEnd();
  PetscCheck(m->jacobian_lag >= 1, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_mri_jacobian_lag must be at least 1, got %" PetscInt_FMT, m->jacobian_lag);
  PetscCheck(m->substeps >= 1, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_mri_substeps must be at least 1, got %" PetscInt_FMT, m->substeps);
  if (!m->fast) PetscCall(CreateFast(ts, m));
  PetscCall(TSSetFromOptions(m->fast));
  PetscFunctionReturn(0);
}

PetscErrorCode TSView_MRI(TS ts, PetscViewer viewer) {
  Multirate *m = Data(ts);
  PetscFunctionBeginUser;
  PetscCall(PetscViewerASCIIPrintf(viewer, "  %" PetscInt_FMT " inner steps per step of:\n",
                                   m->substeps));
  PetscCall(PetscViewerASCIIPushTab(viewer));
  if (m->fast) PetscCall(TSView(m->fast, viewer));
  PetscCall(PetscViewerASCIIPopTab(viewer));
  PetscFunctionReturn(0);
}

PetscErrorCode TSReset_MRI(TS ts) {
  Multirate *m = Data(ts);
  PetscFunctionBeginUser;
  PetscCall(VecDestroy(&m->E0));
  PetscCall(VecDestroy(&m->E1));
  PetscCall(VecDestroy(&m->Y));
  PetscFunctionReturn(0);
}

PetscErrorCode TSDestroy_MRI(TS ts) {
  Multirate *m = Data(ts);
  PetscFunctionBeginUser;
  PetscCall(TSReset_MRI(ts));
  PetscCall(TSDestroy(&m->fast));
  delete m;
  ts->data = nullptr;
  PetscFunctionReturn(0);
}

PetscErrorCode TSCreate_MRI(TS ts) {
  PetscFunctionBeginUser;
  ts->data = new Multirate;
  ts->ops->setup = TSSetUp_MRI;
  ts->ops->step = TSStep_MRI;
  ts->ops->reset = TSReset_MRI;
  ts->ops->destroy = TSDestroy_MRI;
  ts->ops->setfromoptions = TSSetFromOptions_MRI;
  ts->ops->view = TSView_MRI;
  ts->usessnes = PETSC_FALSE;
  ts->default_adapt_type = TSADAPTNONE;
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode MultirateRegister() {
  return TSRegister(kTypeName, TSCreate_MRI);
}

PetscErrorCode MultirateCheck(TS ts) {
  PetscBool mri, fixed;
  TSAdapt adapt;
  PetscFunctionBeginUser;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, kTypeName, &mri));
  if (!mri) PetscFunctionReturn(0);
  PetscCall(TSGetAdapt(ts, &adapt));
  PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &fixed));
  PetscCheck(fixed, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_INCOMP,
             "-ts_type mri takes fixed steps: give -ts_adapt_type none (the inner steps may "
             "adapt: -mri_ts_adapt_type)");
  PetscFunctionReturn(0);
}

PetscErrorCode MultirateGetFastTS(TS ts, TS *fast) {
  PetscBool mri;
  PetscFunctionBeginUser;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, kTypeName, &mri));
  *fast = mri ? Data(ts)->fast : nullptr;
  PetscFunctionReturn(0);
}

} // namespace flagella
