// flagella: flexible bacterial flagella in a viscous fluid by the generalized immersed
// boundary method (Lim & Peskin, Phys. Rev. E 85, 036307, 2012).
//
//   flagella -options_file options/quick_single_ccw.opts [-help] [more options]
#include "run/simulation.hpp"

#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

static const char help[] =
    "flagella: Kirchhoff-rod flagella driven by rotary motors in a periodic viscous fluid,\n"
    "coupled by the generalized immersed boundary method (Lim & Peskin 2012).\n"
    "Scenes are options files: flagella -options_file options/quick_single_ccw.opts\n"
    "The flagella options come together after PETSc's options for all programs and before\n"
    "those of PETSc's solvers (TS, SNES, KSP, PC).\n"
    "Adaptive steps (-ts_adapt_type basic) without -ts_rtol/-ts_atol use PETSc's 1e-4, which\n"
    "costs shape accuracy: quick_single_ccw.opts with -ts_type rosw from -ts_dt 1e-3 has its\n"
    "helix radius 5.4 % small (1e-5: 1.4 %, 1e-6: 0.25 %) against fixed steps of 2e-6 s.\n"
    "A motor may turn at most 1/8 turn per step; -max_strain is at most 1.\n";

// Errors in our own words: one line with the message, without PETSc's banner, traceback and
// list of options left (the message of every check names the option and the value).
static PetscErrorCode OneLineErrorHandler(MPI_Comm comm, int line, const char *func,
                                          const char *file, PetscErrorCode n, PetscErrorType p,
                                          const char *mess, void *) {
  int rank = 0;
  if (p != PETSC_ERROR_INITIAL) return n;
  if (comm != MPI_COMM_NULL) MPI_Comm_rank(comm, &rank);
  if (rank != 0) return n;
  const char *text;
  PetscErrorMessage(n, &text, nullptr);
  if (mess && mess[0])
    std::fprintf(stderr, "flagella: error: %s\n", mess);
  else
    std::fprintf(stderr, "flagella: error: %s (in %s at %s:%d)\n", text ? text : "", func, file,
                 line);
  return n;
}

// PETSc says only "Unable to open options file F" for a missing -options_file, also for one
// included by another file, whose relative paths are relative to the working directory, not
// to the including file. So every file, from the command line on, is opened here first.
static bool OptionsFilesReadable(int argc, char **argv) {
  std::vector<std::pair<std::string, std::string>> todo; // file, where it is included
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "-options_file") todo.push_back({argv[i + 1], "the command line"});
  std::set<std::string> seen;
  while (!todo.empty()) {
    const auto [file, by] = todo.back();
    todo.pop_back();
    if (!seen.insert(file).second) continue;
    std::ifstream in(file);
    if (!in) {
      char cwd[4096] = "";
      if (!getcwd(cwd, sizeof(cwd))) cwd[0] = 0;
      std::fprintf(stderr,
                   "flagella: error: -options_file %s (given in %s) cannot be opened; relative "
                   "paths are relative to the directory flagella runs in (%s), also inside "
                   "options files\n",
                   file.c_str(), by.c_str(), cwd);
      return false;
    }
    std::string line, word, previous;
    while (std::getline(in, line)) {
      std::istringstream words(line.substr(0, line.find('#')));
      for (previous.clear(); words >> word; previous = word)
        if (previous == "-options_file") todo.push_back({word, file});
    }
  }
  return true;
}

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  int rank, readable = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank == 0) readable = OptionsFilesReadable(argc, argv);
  MPI_Bcast(&readable, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (!readable) {
    MPI_Finalize();
    return 1;
  }
  PetscCall(PetscInitialize(&argc, &argv, nullptr, help));
  PetscCall(PetscPushErrorHandler(OneLineErrorHandler, nullptr));
  PetscErrorCode ierr;
  int code = 0;
  {
    flagella::Simulation sim;
    ierr = sim.Setup(PETSC_COMM_WORLD);
    if (!ierr) ierr = sim.Run();
    code = sim.ExitCode();
    if (!ierr) ierr = sim.Destroy();
  }
  PetscCall(PetscPopErrorHandler());
  PetscCall(PetscFinalize());
  MPI_Finalize();
  return ierr ? (int)ierr : code;
}
