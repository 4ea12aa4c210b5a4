// flagella: flexible bacterial flagella in a viscous fluid by the generalized immersed
// boundary method (Lim & Peskin, Phys. Rev. E 85, 036307, 2012).
//
//   flagella -options_file options/quick_single_ccw.opts [-help] [more options]
#include "run/simulation.hpp"

static const char help[] =
    "flagella: Kirchhoff-rod flagella driven by rotary motors in a periodic viscous fluid,\n"
    "coupled by the generalized immersed boundary method (Lim & Peskin 2012).\n"
    "Scenes are options files: flagella -options_file options/quick_single_ccw.opts\n";

int main(int argc, char **argv) {
  PetscCall(PetscInitialize(&argc, &argv, nullptr, help));
  flagella::Simulation sim;
  PetscCall(sim.Setup(PETSC_COMM_WORLD));
  PetscCall(sim.Run());
  const int code = sim.ExitCode();
  PetscCall(sim.Destroy());
  PetscCall(PetscFinalize());
  return code;
}
