// Benchmark of whole Stokes IB steps (DESIGN.md sections 5-7) of a scene given by options, e.g.
//
//   bench_ib_step -options_file options/single_ccw.opts -grid_n 64 [-bench_solvers fft,cg+mg]
//
// For each fluid solver configuration of -bench_solvers it builds a flagella::Simulation from the
// options, runs -bench_warmup + -bench_steps time steps through Simulation::Run (the real TS,
// right-hand side, post-step checks and output), and prints the median over the timed steps of
// the whole step and of each -log_view stage of the coupling (rod loads, spreading, fluid solve,
// interpolation) and of the output, the rest being the TS overhead. The repulsion between rods,
// part of the rod loads, is timed apart by evaluating that load law alone on the final state.
// Two references are timed before the scenes in the same run, in alternation: a bare periodic
// Stokes solve by FFT (StokesSolver, random zero-mean forcing) on the same grid, and outside our
// code FFTW alone doing three real-to-complex and three complex-to-real transforms of the grid
// (fftw_reference.hpp); the median ratio of the solve to the round before it is printed.
// -fft_threads applies to all. Times are the maximum over ranks of each rank's median. Each
// configuration sets only -fluid_solver and the -pressure_/-velocity_ pc_type (and for mg1, pfmg1,
// pfmg2 a Richardson iteration of that many multigrid cycles per solve, as
// options/krylov_cycles.opts); other options under those prefixes (e.g. -pressure_ksp_rtol) apply
// to every Krylov row. The scenes write to -bench_output_dir (default /tmp/flagella_bench_ib_step).
#include "fftw_reference.hpp"
#include "fluid/fluid.hpp"
#include "grid/log_stage.hpp"
#include "ib/load_laws.hpp"
#include "run/simulation.hpp"

#include <petscts.h>

#include <algorithm>
#include <array>
#include <string>
#include <vector>

using namespace flagella;

namespace {

struct Config {
  const char *name;
  const char *solver; // -fluid_solver
  const char *pc;     // -pressure_/-velocity_pc_type, or null (FFT)
  const char *cycles; // null: CG to its tolerance; "k": k multigrid cycles per solve (Richardson)
};

const Config configs[] = {
    {"fft", "fft", nullptr, nullptr},       {"cg+mg", "krylov", "mg", nullptr},
    {"cg+pfmg", "krylov", "pfmg", nullptr}, {"mg1", "krylov", "mg", "1"},
    {"pfmg1", "krylov", "pfmg", "1"},       {"pfmg2", "krylov", "pfmg", "2"},
};
const char *const config_names = "fft, cg+mg, cg+pfmg, mg1, pfmg1, pfmg2";

enum StageIndex { LOADS, SPREAD, FLUID, INTERP, OUTPUT, NSTAGES };
const char *const stage_names[NSTAGES] = {"Rod loads", "Spreading", "Fluid solve", "Interpolation",
                                          "Output"};

// Wall time and accumulated stage times at each TS monitor call (the end of each step).
struct Recorder {
  std::vector<double> wall;
  std::vector<std::array<double, NSTAGES>> stages;
};

PetscErrorCode StageTimes(std::array<double, NSTAGES> &times) {
  PetscFunctionBeginUser;
  for (int s = 0; s < NSTAGES; ++s) PetscCall(LogStageTime(stage_names[s], &times[s]));
  PetscFunctionReturn(0);
}

PetscErrorCode Record(TS, PetscInt, PetscReal, Vec, void *ctx) {
  auto *rec = static_cast<Recorder *>(ctx);
  std::array<double, NSTAGES> times;
  PetscFunctionBeginUser;
  PetscCall(StageTimes(times));
  rec->wall.push_back(MPI_Wtime());
  rec->stages.push_back(times);
  PetscFunctionReturn(0);
}

// The maximum over ranks of each rank's value.
PetscErrorCode MaxOverRanks(double &value) {
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD));
  PetscFunctionReturn(0);
}

// Median times of one bare FFT Stokes solve on the grid of the options and of one round of the
// FFTW reference, in alternation, and the median ratio of the two in a pair.
struct BareTimes {
  double solve = 0, fftw = 0, ratio = 0;
};
PetscErrorCode BareFftStokes(PetscInt solves, BareTimes &bare, std::array<PetscInt, 3> &n) {
  Grid g;
  Vec f, u;
  PetscRandom rnd;
  StokesSolver stokes;
  FluidParams params;
  FftwReference reference;
  std::vector<double> times, fftw, ratio;

  PetscFunctionBeginUser;
  PetscCall(GridCreateFromOptions(PETSC_COMM_WORLD, nullptr, g));
  n = g.n;
  PetscCall(DMCreateGlobalVector(g.vec, &f));
  PetscCall(VecDuplicate(f, &u));
  PetscCall(PetscRandomCreate(PETSC_COMM_WORLD, &rnd));
  PetscCall(PetscRandomSetInterval(rnd, -1, 1));
  PetscCall(VecSetRandom(f, rnd));
  PetscCall(RemoveComponentMeans(g, f));
  PetscCall(FluidParamsFromOptions(PETSC_COMM_WORLD, nullptr, params));
  params.solver = FLUID_SOLVER_FFT;
  PetscCall(stokes.Create(g, params));
  PetscCall(reference.Create(PETSC_COMM_WORLD, n, params));
  PetscCall(stokes.Solve(f, u)); // warm-up
  for (PetscInt i = 0; i < solves; ++i) {
    double t;
    PetscCall(reference.Round(t));
    fftw.push_back(t);
    PetscCallMPI(MPI_Barrier(PETSC_COMM_WORLD));
    const double t0 = MPI_Wtime();
    PetscCall(stokes.Solve(f, u));
    t = MPI_Wtime() - t0;
    PetscCall(MaxOverRanks(t));
    times.push_back(t);
    ratio.push_back(t / fftw.back());
  }
  bare = {Median(times), Median(fftw), Median(ratio)};
  reference.Destroy();
  PetscCall(stokes.Destroy());
  PetscCall(PetscRandomDestroy(&rnd));
  for (Vec *v : {&f, &u}) PetscCall(VecDestroy(v));
  PetscCall(GridDestroy(g));
  PetscFunctionReturn(0);
}

// Median time of the repulsion law alone on the state Y (0 with fewer than two rods).
PetscErrorCode RepulsionTime(Simulation &sim, double &median) {
  const RodSet &rods = sim.Rods();
  std::vector<RodNodes> nodes;
  std::vector<RodLoads> loads(rods.rods.size());
  std::vector<double> times;
  PetscReal t;

  PetscFunctionBeginUser;
  median = 0;
  if (rods.rods.size() < 2) PetscFunctionReturn(0);
  PetscCall(RodStateGetNodes(rods, sim.State(), nodes));
  PetscCall(TSGetTime(sim.Stepper(), &t));
  for (size_t r = 0; r < nodes.size(); ++r) loads[r].Resize(nodes[r].size());
  RepulsionLoadLaw law(sim.Repulsion());
  for (int i = 0; i < 11; ++i) {
    for (auto &l : loads) l.SetZero();
    const double t0 = MPI_Wtime();
    law.AddLoads(rods, t, nodes, loads);
    times.push_back(MPI_Wtime() - t0);
  }
  median = Median(times);
  PetscCall(MaxOverRanks(median));
  PetscFunctionReturn(0);
}

struct StepTimes {
  double whole = 0, loads = 0, repulsion = 0, spread = 0, fluid = 0, interp = 0, output = 0, ts = 0;
};

PetscErrorCode RunScene(const Config &cfg, PetscInt warmup, PetscInt steps, StepTimes &out) {
  Simulation sim;
  Recorder rec;
  std::vector<std::string> names;

  PetscFunctionBeginUser;
  const auto set = [&](const std::string &name, const char *value) -> PetscErrorCode {
    PetscFunctionBeginUser;
    PetscCall(PetscOptionsSetValue(nullptr, name.c_str(), value));
    names.push_back(name);
    PetscFunctionReturn(0);
  };
  PetscCall(set("-fluid_solver", cfg.solver));
  for (const char *prefix : {"-pressure_", "-velocity_"}) {
    const std::string p = prefix;
    if (cfg.pc) PetscCall(set(p + "pc_type", cfg.pc));
    if (cfg.cycles) { // as options/krylov_cycles.opts
      PetscCall(set(p + "ksp_type", "richardson"));
      PetscCall(set(p + "ksp_max_it", cfg.cycles));
      PetscCall(set(p + "ksp_norm_type", "none"));
      PetscCall(set(p + "ksp_convergence_test", "skip"));
    }
  }
  const std::string max_steps = std::to_string(warmup + steps);
  PetscCall(set("-ts_max_steps", max_steps.c_str()));
  PetscCall(sim.Setup(PETSC_COMM_WORLD));
  PetscCall(TSMonitorSet(sim.Stepper(), Record, &rec, nullptr));
  PetscCall(sim.Run());
  PetscCheck(!sim.Stopped(), PETSC_COMM_WORLD, PETSC_ERR_NOT_CONVERGED,
             "bench_ib_step: the scene stopped: %s", sim.StopReason().c_str());
  PetscCheck((PetscInt)rec.wall.size() == warmup + steps + 1, PETSC_COMM_WORLD, PETSC_ERR_PLIB,
             "bench_ib_step: recorded %zu steps, expected %" PetscInt_FMT, rec.wall.size() - 1,
             warmup + steps);
  std::vector<double> whole, stage[NSTAGES], ts;
  for (size_t i = (size_t)warmup + 1; i < rec.wall.size(); ++i) {
    whole.push_back(rec.wall[i] - rec.wall[i - 1]);
    double rest = whole.back();
    for (int s = 0; s < NSTAGES; ++s) {
      stage[s].push_back(rec.stages[i][s] - rec.stages[i - 1][s]);
      rest -= stage[s].back();
    }
    ts.push_back(rest);
  }
  out.whole = Median(whole);
  out.loads = Median(stage[LOADS]);
  out.spread = Median(stage[SPREAD]);
  out.fluid = Median(stage[FLUID]);
  out.interp = Median(stage[INTERP]);
  out.output = Median(stage[OUTPUT]);
  out.ts = Median(ts);
  for (double *v :
       {&out.whole, &out.loads, &out.spread, &out.fluid, &out.interp, &out.output, &out.ts})
    PetscCall(MaxOverRanks(*v));
  PetscCall(RepulsionTime(sim, out.repulsion));
  out.loads = std::max(0.0, out.loads - out.repulsion);
  PetscCall(sim.Destroy());
  for (const auto &name : names) PetscCall(PetscOptionsClearValue(nullptr, name.c_str()));
  PetscFunctionReturn(0);
}

} // namespace

int main(int argc, char **argv) {
  PetscInt steps = 10, warmup = 3, solves = 10;
  char solvers[256] = "fft,cg+mg,cg+pfmg", dir[PETSC_MAX_PATH_LEN] = "/tmp/flagella_bench_ib_step";
  PetscMPIInt size;

  PetscCall(PetscInitialize(&argc, &argv, nullptr,
                            "Times whole Stokes IB steps of a scene per stage, for each fluid "
                            "solver, against a bare FFT Stokes solve of the same grid.\n"));
  PetscCall(PetscLogDefaultBegin());
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "IB step benchmark", "bench_ib_step");
  PetscCall(PetscOptionsInt("-bench_steps", "Timed steps per configuration (median)",
                            "bench_ib_step", steps, &steps, nullptr));
  PetscCall(PetscOptionsInt("-bench_warmup", "Untimed steps before the timed ones", "bench_ib_step",
                            warmup, &warmup, nullptr));
  PetscCall(PetscOptionsInt("-bench_fft_solves", "Timed bare FFT Stokes solves (median)",
                            "bench_ib_step", solves, &solves, nullptr));
  PetscCall(PetscOptionsString("-bench_solvers",
                               "Comma-separated configurations: fft, cg+mg, cg+pfmg, mg1, "
                               "pfmg1, pfmg2",
                               "bench_ib_step", solvers, solvers, sizeof(solvers), nullptr));
  PetscCall(PetscOptionsString("-bench_output_dir", "Output directory of the scenes",
                               "bench_ib_step", dir, dir, sizeof(dir), nullptr));
  PetscOptionsEnd();
  PetscCheck(steps >= 1 && warmup >= 1, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-bench_steps and -bench_warmup must be >= 1, got %" PetscInt_FMT ", %" PetscInt_FMT,
             steps, warmup);
  PetscCall(PetscOptionsSetValue(nullptr, "-output_dir", dir));
  // The Krylov options given for the Krylov rows are unused by the FFT row.
  PetscCall(PetscOptionsSetValue(nullptr, "-allow_unused_options", "true"));

  BareTimes bare_times;
  std::array<PetscInt, 3> n{};
  FluidParams fluid;
  PetscCall(FluidParamsFromOptions(PETSC_COMM_WORLD, nullptr, fluid));
  PetscCall(BareFftStokes(solves, bare_times, n));
  const double bare = bare_times.solve;
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "\nIB step, %" PetscInt_FMT "x%" PetscInt_FMT "x%" PetscInt_FMT
                        " cells, %d rank(s), %" PetscInt_FMT
                        " FFTW thread(s); median of %" PetscInt_FMT " steps after %" PetscInt_FMT
                        "; ms per step\nbare FFTW, 3 r2c + 3 c2r: %.2f ms\n"
                        "bare FFT Stokes solve: %.2f ms (%.2f x bare FFTW, median of the "
                        "ratios of %" PetscInt_FMT " alternating pairs)\n",
                        n[0], n[1], n[2], size, fluid.fft_threads, steps, warmup,
                        1e3 * bare_times.fftw, 1e3 * bare, bare_times.ratio, solves));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%-10s %9s %8s %8s %8s %9s %8s %8s %8s %9s %8s\n",
                        "solver", "step", "loads", "repuls", "spread", "fluid", "interp", "TS",
                        "output", "step/bare", "/fft"));
  double fft_step = 0;
  const std::string list = solvers;
  for (size_t pos = 0; pos < list.size();) {
    const size_t end = std::min(list.find(',', pos), list.size());
    const std::string name = list.substr(pos, end - pos);
    pos = end + 1;
    const Config *cfg = nullptr;
    for (const Config &c : configs)
      if (name == c.name) cfg = &c;
    PetscCheck(cfg, PETSC_COMM_WORLD, PETSC_ERR_ARG_UNKNOWN_TYPE,
               "-bench_solvers: unknown configuration %s (%s)", name.c_str(), config_names);
    StepTimes t;
    PetscCall(RunScene(*cfg, warmup, steps, t));
    if (name == "fft") fft_step = t.whole;
    char vs_fft[32] = "-";
    if (fft_step > 0) PetscCall(PetscSNPrintf(vs_fft, sizeof(vs_fft), "%.2f", t.whole / fft_step));
    PetscCall(PetscPrintf(
        PETSC_COMM_WORLD, "%-10s %9.2f %8.2f %8.2f %8.2f %9.2f %8.2f %8.2f %8.2f %9.2f %8s\n",
        cfg->name, 1e3 * t.whole, 1e3 * t.loads, 1e3 * t.repulsion, 1e3 * t.spread, 1e3 * t.fluid,
        1e3 * t.interp, 1e3 * t.ts, 1e3 * t.output, t.whole / bare, vs_fft));
  }
  PetscCall(PetscFinalize());
  return 0;
}
