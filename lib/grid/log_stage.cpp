// -log_view stages with an event that spans each (log_stage.hpp).
#include "grid/log_stage.hpp"

namespace flagella {

PetscErrorCode LogStageRegister(const char *name, LogStage &s) {
  static PetscClassId classid = 0;
  PetscFunctionBeginUser;
  if (!classid) PetscCall(PetscClassIdRegister("flagella", &classid));
  PetscCall(PetscLogStageRegister(name, &s.stage));
  PetscCall(PetscLogEventRegister(name, classid, &s.event));
  PetscFunctionReturn(0);
}

PetscErrorCode LogStageTime(const char *name, double *time) {
  PetscLogStage stage = -1;
  PetscLogEvent event = -1;
  PetscEventPerfInfo info;
  PetscFunctionBeginUser;
  *time = 0;
  PetscCall(PetscLogStageGetId(name, &stage));
  PetscCall(PetscLogEventGetId(name, &event));
  if (stage < 0 || event < 0) PetscFunctionReturn(0);
  PetscCall(PetscLogEventGetPerfInfo(stage, event, &info));
  *time = info.time;
  PetscFunctionReturn(0);
}

} // namespace flagella
