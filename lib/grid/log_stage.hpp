// -log_view stages: a call that runs inside one (here, the lowest layer that links PETSc).
#pragma once

#include <petsclog.h>

namespace flagella {

// A -log_view stage and an event of the same name that spans it, so that the time spent in
// the stage can be read through PETSc's public API (LogStageTime).
struct LogStage {
  PetscLogStage stage = -1;
  PetscLogEvent event = -1;
};

PetscErrorCode LogStageRegister(const char *name, LogStage &s);

// Registers the stage `name` on first use and runs f() inside it.
template <class F> PetscErrorCode InLogStage(const char *name, LogStage &s, F &&f) {
  PetscFunctionBeginUser;
  if (s.stage < 0) PetscCall(LogStageRegister(name, s));
  PetscCall(PetscLogStagePush(s.stage));
  PetscCall(PetscLogEventBegin(s.event, 0, 0, 0, 0));
  PetscCall(f());
  PetscCall(PetscLogEventEnd(s.event, 0, 0, 0, 0));
  PetscCall(PetscLogStagePop());
  PetscFunctionReturn(0);
}

// The time this rank has spent so far in the InLogStage calls of `name` (0 before the first);
// needs PETSc's logging on (-log_view, or PetscLogDefaultBegin).
PetscErrorCode LogStageTime(const char *name, double *time);

} // namespace flagella
