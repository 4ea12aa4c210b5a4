// Benchmark of one periodic Stokes solve (-mu L u + G p = f, D u = 0; DESIGN.md section 3) for the
// FFT path and each Krylov preconditioner, on the grids given by -bench_n (default 64,128; unit
// box). The forcing is pseudo-random with zero mean. After an untimed first solve, "cold" starts
// from zero; "warm" re-solves with the previous solution as initial guess after the forcing is
// perturbed by 1e-4 relative, as in successive time steps. Times are the maximum over ranks;
// ratios are to the FFT path of the same run, and the first row is the reference outside our code:
// FFTW alone doing three real-to-complex and three complex-to-real transforms of the grid
// (fftw_reference.hpp, median of 10 rounds). The FFT path's ratio to it is the median over 10
// pairs of a reference round and a solve in alternation. -fft_threads and -fft_plan_rigor apply
// to both. Krylov tolerances are the solver defaults (CG, rtol 1e-8); each row sets its own
// -pressure_/-velocity_ PC options, other options under those prefixes (e.g.
// -pressure_ksp_rtol) apply to every row.
#include "fftw_reference.hpp"
#include "fluid/fluid.hpp"

#include <petscksp.h>

#include <algorithm>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

using namespace flagella;

namespace {

struct Config {
  const char *name;
  FluidSolverType type;
  const char *options; // applied to both -pressure_ and -velocity_
};

const Config configs[] = {
    {"fft", FLUID_SOLVER_FFT, ""},
    {"cg+mg", FLUID_SOLVER_KRYLOV, "pc_type mg"},
    {"cg+mg-galerkin", FLUID_SOLVER_KRYLOV, "pc_type mg pc_mg_galerkin"},
    {"cg+boomeramg", FLUID_SOLVER_KRYLOV, "pc_type hypre pc_hypre_type boomeramg"},
    {"cg+pfmg", FLUID_SOLVER_KRYLOV, "pc_type pfmg"},
    {"cg+gamg", FLUID_SOLVER_KRYLOV, "pc_type gamg"},
};

// Sets "-<prefix><key> <value>" for each "key value" / "key" token of `options`; records names.
PetscErrorCode SetPrefixedOptions(const char *prefix, const std::string &options,
                                  std::vector<std::string> &names) {
  PetscFunctionBeginUser;
  std::vector<std::string> tokens;
  for (size_t pos = 0; pos < options.size();) {
    const size_t end = options.find(' ', pos);
    tokens.push_back(options.substr(pos, end - pos));
    pos = end == std::string::npos ? options.size() : end + 1;
  }
  // Keys are the tokens starting with "pc_"/"ksp_"; anything else is the value of the previous key.
  for (size_t i = 0; i < tokens.size(); ++i) {
    const std::string name = std::string("-") + prefix + tokens[i];
    const bool has_value = i + 1 < tokens.size() && tokens[i + 1].rfind("pc_", 0) != 0 &&
                           tokens[i + 1].rfind("ksp_", 0) != 0;
    PetscCall(
        PetscOptionsSetValue(nullptr, name.c_str(), has_value ? tokens[++i].c_str() : nullptr));
    names.push_back(name);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode RandomMeanFree(const Grid &g, PetscRandom rnd, Vec f) {
  PetscFunctionBeginUser;
  PetscCall(VecSetRandom(f, rnd));
  PetscCall(RemoveComponentMeans(g, f));
  PetscFunctionReturn(0);
}

template <class Body>
PetscErrorCode Timed(MPI_Comm comm, PetscLogDouble &seconds, const Body &body) {
  PetscLogDouble t0, t1, local;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Barrier(comm));
  PetscCall(PetscTime(&t0));
  PetscCall(body());
  PetscCall(PetscTime(&t1));
  local = t1 - t0;
  PetscCallMPI(MPI_Allreduce(&local, &seconds, 1, MPI_DOUBLE, MPI_MAX, comm));
  PetscFunctionReturn(0);
}

// Whether row `name` is in the comma-separated list ",a,b,".
bool Selected(const std::string &list, const char *name) {
  return list.find(std::string(",") + name + ",") != std::string::npos;
}

PetscErrorCode BenchGrid(PetscInt n, const FluidParams &fft, const std::string &list) {
  Grid g;
  Vec f, df, u;
  PetscRandom rnd;
  PetscReal fnorm, dnorm;
  PetscMPIInt size;
  PetscLogDouble fft_cold = 0, fft_warm = 0;

  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscCall(GridCreate(PETSC_COMM_WORLD, {n, n, n}, {1, 1, 1}, g));
  PetscCall(DMCreateGlobalVector(g.vec, &f));
  PetscCall(VecDuplicate(f, &df));
  PetscCall(VecDuplicate(f, &u));
  PetscCall(PetscRandomCreate(PETSC_COMM_WORLD, &rnd));
  PetscCall(PetscRandomSetInterval(rnd, -1, 1));
  PetscCall(PetscRandomSetSeed(rnd, 12345));
  PetscCall(PetscRandomSeed(rnd));
  PetscCall(RandomMeanFree(g, rnd, f));
  PetscCall(RandomMeanFree(g, rnd, df));
  PetscCall(VecNorm(f, NORM_2, &fnorm));
  PetscCall(VecNorm(df, NORM_2, &dnorm));
  PetscCall(VecScale(df, 1e-4 * fnorm / dnorm));

  FftwReference reference;
  std::vector<double> fftw_rounds;
  PetscCall(reference.Create(PETSC_COMM_WORLD, {n, n, n}, fft));
  for (int i = 0; i < 10; ++i) {
    double t;
    PetscCall(reference.Round(t));
    fftw_rounds.push_back(t);
  }
  const double fftw = Median(fftw_rounds);
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "\nStokes solve, %" PetscInt_FMT "^3 cells, %d rank(s), %" PetscInt_FMT
                        " FFTW thread(s)\n"
                        "%-16s %9s %9s %8s %9s %8s  %-14s %-14s\n",
                        n, size, fft.fft_threads, "solver", "setup s", "cold s", "/fft", "warm s",
                        "/fft", "its cold p,u", "its warm p,u"));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%-16s %9s %9.4f\n", "fftw 3r2c+3c2r", "-", fftw));
  for (const Config &cfg : configs) {
    if (!Selected(list, cfg.name)) continue;
    std::vector<std::string> names;
    PetscCall(SetPrefixedOptions("pressure_", cfg.options, names));
    PetscCall(SetPrefixedOptions("velocity_", cfg.options, names));
    FluidParams params = fft;
    params.solver = cfg.type;
    StokesSolver stokes;
    PetscLogDouble setup, cold, warm;
    PetscCall(Timed(PETSC_COMM_WORLD, setup, [&]() { return stokes.Create(g, params); }));
    for (const auto &name : names) PetscCall(PetscOptionsClearValue(nullptr, name.c_str()));
    // An untimed first solve sets up what PETSc creates lazily (scatters, PC internals).
    PetscCall(stokes.Solve(f, u));
    PetscCall(stokes.ResetInitialGuess());
    PetscCall(Timed(PETSC_COMM_WORLD, cold, [&]() { return stokes.Solve(f, u); }));
    const auto its_cold = stokes.LastIterations();
    PetscCall(VecAXPY(f, 1, df));
    PetscCall(Timed(PETSC_COMM_WORLD, warm, [&]() { return stokes.Solve(f, u); }));
    PetscCall(VecAXPY(f, -1, df));
    const auto its_warm = stokes.LastIterations();
    // The FFT path against the reference in alternating pairs: the median of their ratios.
    std::vector<double> ratios;
    for (int i = 0; cfg.type == FLUID_SOLVER_FFT && i < 10; ++i) {
      PetscLogDouble t, solve;
      PetscCall(reference.Round(t));
      PetscCall(Timed(PETSC_COMM_WORLD, solve, [&]() { return stokes.Solve(f, u); }));
      ratios.push_back(solve / t);
    }
    PetscCall(stokes.Destroy());
    if (cfg.type == FLUID_SOLVER_FFT) fft_cold = cold, fft_warm = warm;
    char ic[32], iw[32];
    PetscCall(PetscSNPrintf(ic, sizeof(ic), "%d,%d", (int)its_cold[0], (int)its_cold[1]));
    PetscCall(PetscSNPrintf(iw, sizeof(iw), "%d,%d", (int)its_warm[0], (int)its_warm[1]));
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%-16s %9.3f %9.4f %8.1f %9.4f %8.1f  %-14s %-14s\n",
                          cfg.name, setup, cold, cold / fft_cold, warm, warm / fft_warm, ic, iw));
    if (cfg.type == FLUID_SOLVER_FFT)
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%-16s %9s %9.2f  (median of 10 alternating pairs)\n",
                            "  fft / fftw", "-", Median(ratios)));
  }
  reference.Destroy();
  PetscCall(PetscRandomDestroy(&rnd));
  for (Vec *v : {&f, &df, &u}) PetscCall(VecDestroy(v));
  PetscCall(GridDestroy(g));
  PetscFunctionReturn(0);
}

} // namespace

int main(int argc, char **argv) {
  PetscInt sizes[8] = {64, 128}, nsizes = 8;
  char solvers[256] = "fft,cg+mg,cg+mg-galerkin,cg+boomeramg,cg+pfmg,cg+gamg";
  PetscBool set;

  PetscCall(PetscInitialize(&argc, &argv, nullptr,
                            "Times one periodic Stokes solve for the FFT path and each Krylov "
                            "preconditioner.\n"));
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Stokes benchmark", "bench_stokes");
  PetscCall(PetscOptionsIntArray("-bench_n", "Grid sizes N (N^3 cells) to time", "bench_stokes",
                                 sizes, &nsizes, &set));
  PetscCall(PetscOptionsString("-bench_solvers",
                               "Comma-separated rows to time: fft, cg+mg, cg+mg-galerkin, "
                               "cg+boomeramg, cg+pfmg, cg+gamg",
                               "bench_stokes", solvers, solvers, sizeof(solvers), nullptr));
  PetscOptionsEnd();
  if (!set) nsizes = 2;
  const std::string list = std::string(",") + solvers + ",";
  const auto known = std::count_if(std::begin(configs), std::end(configs),
                                   [&](const Config &c) { return Selected(list, c.name); });
  PetscCheck(known == std::count(list.begin(), list.end(), ',') - 1, PETSC_COMM_WORLD,
             PETSC_ERR_ARG_UNKNOWN_TYPE,
             "-bench_solvers: unknown row in %s (fft, cg+mg, cg+mg-galerkin, cg+boomeramg, "
             "cg+pfmg, cg+gamg)",
             solvers);
  FluidParams fft; // -fft_threads, -fft_plan_rigor for the FFT path and the reference
  PetscCall(FluidParamsFromOptions(PETSC_COMM_WORLD, nullptr, fft));
  for (PetscInt i = 0; i < nsizes; ++i) PetscCall(BenchGrid(sizes[i], fft, list));
  PetscCall(PetscFinalize());
  return 0;
}
