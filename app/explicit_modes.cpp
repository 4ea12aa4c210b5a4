// The stiffest modes of what a time stepper integrates explicitly, at one state of a scene:
//
//   explicit_modes -options_file R/options.txt -restart R/checkpoint_91198.h5 -output_dir out/m
//   (R = postprocess/runs/64/pair_ll_ccw_ccw)
//
// It builds the flagella::Simulation of the options (with -restart, at the checkpoint's state
// Y), and runs a power iteration on the Jacobian of the TS right-hand side E, by forward
// differences: J v = (E(Y + eps v) - E(Y)) / eps. For the split types (-ts_type rosw, ...) E is
// G - L, the coupling's velocities less the local part that they integrate implicitly; for
// explicit types E = G. The iteration converges to the eigenvalue of largest modulus; an
// explicit method is stable only for dt |lambda| below a constant of order 2 (2 for Euler on the
// negative real axis), which the tool prints as 2/|lambda|. Then it describes the mode: its
// share in positions against quaternions, in nodes near another rod (nearest node of another
// rod within 2 D, D = -ib_repulsion_distance), and its largest node. Nothing is time stepped;
// the output directory receives what Simulation::Setup writes. One rank. With -modes_stage_dt
// dt1,dt2,... it also finds, for a split type, the eigenvalue of largest modulus of the stage
// operator (I - gamma dt J_L)^{-1} dt J_E of a W-method (J_L from the TS's IJacobian, LU), and
// by a second iteration shifted by that eigenvalue, the one at the other end of the spectrum.
#include "run/simulation.hpp"

#include <petscts.h>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace flagella;

namespace {

// The distance from node k of rod r to the nearest node of any other rod (infinity for one rod).
double OtherRodDistance(const std::vector<RodNodes> &nodes, size_t r, size_t k) {
  double d = INFINITY;
  for (size_t s = 0; s < nodes.size(); ++s)
    if (s != r)
      for (const Eigen::Vector3d &X : nodes[s].X) d = std::min(d, (X - nodes[r].X[k]).norm());
  return d;
}

// Power iteration for the eigenvalue of largest modulus of the operator apply(v, w): w = A v.
// Returns |A v| and v.A v of the last iterate, and the iterate in v.
template <class Apply>
PetscErrorCode PowerIteration(PetscInt iterations, Vec v, Vec w, const Apply &apply,
                              PetscReal &modulus, PetscReal &rayleigh) {
  PetscRandom rnd;
  PetscReal norm;
  PetscFunctionBeginUser;
  PetscCall(PetscRandomCreate(PETSC_COMM_WORLD, &rnd));
  PetscCall(PetscRandomSetInterval(rnd, -1, 1));
  PetscCall(VecSetRandom(v, rnd));
  PetscCall(PetscRandomDestroy(&rnd));
  PetscCall(VecNormalize(v, &norm));
  for (PetscInt it = 1; it <= iterations; ++it) {
    PetscCall(apply(v, w));
    PetscScalar dot;
    PetscCall(VecDot(w, v, &dot));
    rayleigh = PetscRealPart(dot);
    PetscCall(VecNorm(w, NORM_2, &modulus));
    PetscCall(VecCopy(w, v));
    PetscCall(VecNormalize(v, &norm));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Run(PetscInt iterations, PetscReal eps, const std::vector<PetscReal> &stage_dt,
                   PetscReal gamma) {
  Simulation sim;
  Vec E0, E1, Yp, v, w, zero, jv;
  PetscReal t;
  PetscMPIInt size;

  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscCheck(size == 1, PETSC_COMM_WORLD, PETSC_ERR_SUP, "explicit_modes runs on one rank");
  PetscCall(sim.Setup(PETSC_COMM_WORLD));
  TS ts = sim.Stepper();
  Vec Y = sim.State();
  PetscCall(TSGetTime(ts, &t));
  for (Vec *x : {&E0, &E1, &Yp, &v, &w, &zero, &jv}) PetscCall(VecDuplicate(Y, x));
  PetscCall(VecZeroEntries(zero));
  PetscCall(TSComputeRHSFunction(ts, t, Y, E0));
  // J_E v by forward differences.
  const auto jacobian = [&](Vec x, Vec y) -> PetscErrorCode {
    PetscFunctionBeginUser;
    PetscCall(VecWAXPY(Yp, eps, x, Y));
    PetscCall(TSComputeRHSFunction(ts, t, Yp, E1));
    PetscCall(VecWAXPY(y, -1, E0, E1));
    PetscCall(VecScale(y, 1 / eps));
    PetscFunctionReturn(0);
  };
  PetscReal modulus = 0, rayleigh = 0;
  PetscCall(PowerIteration(iterations, v, w, jacobian, modulus, rayleigh));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "at t = %.6f s, %d iterations: largest |lambda| = %.4e 1/s (Rayleigh "
                        "quotient %+.4e): explicit dt scale 2/|lambda| = %.3e s\n",
                        (double)t, (int)iterations, (double)modulus, (double)rayleigh,
                        (double)(2 / modulus)));

  // The mode: shares of |v|^2 by kind of unknown and by closeness to another rod.
  const RodSet &rods = sim.Rods();
  std::vector<RodNodes> nodes;
  PetscCall(RodStateGetNodes(rods, Y, nodes));
  const double D = sim.Repulsion().distance;
  const PetscScalar *a;
  PetscCall(VecGetArrayRead(v, &a));
  double position = 0, rotation = 0, near = 0, largest = -1, largest_distance = 0;
  size_t largest_rod = 0, largest_node = 0;
  for (size_t r = 0; r < nodes.size(); ++r)
    for (size_t k = 0; k < nodes[r].size(); ++k) {
      const PetscScalar *d = a + kRodNodeDof * (rods.offset[r] + k);
      double p = 0, q = 0;
      for (int c = 0; c < 3; ++c) p += d[c] * d[c];
      for (int c = 3; c < kRodNodeDof; ++c) q += d[c] * d[c];
      position += p, rotation += q;
      const double distance = OtherRodDistance(nodes, r, k);
      if (distance < 2 * D) near += p + q;
      if (p + q > largest)
        largest = p + q, largest_rod = r, largest_node = k, largest_distance = distance;
    }
  PetscCall(VecRestoreArrayRead(v, &a));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "mode: %.1f %% positions, %.1f %% quaternions; %.1f %% in nodes within 2 D "
                        "(D = %.4g um) of another rod; largest at rod %zu node %zu (%.1f %% of "
                        "|v|^2, %.3g D from another rod)\n",
                        100 * position, 100 * rotation, 100 * near, D, largest_rod, largest_node,
                        100 * largest, largest_distance / D));

  // The stage operator of a split W-method, S = (I - gamma dt J_L)^{-1} dt J_E
  //   = (shift I - J_L)^{-1} J_E / gamma with shift = 1/(gamma dt), J_L from the TS's IJacobian.
  Mat A, B;
  KSP ksp;
  if (!stage_dt.empty()) {
    PetscCall(TSGetIJacobian(ts, &A, &B, nullptr, nullptr));
    PetscCheck(A, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONGSTATE,
               "-modes_stage_dt needs a split -ts_type (rosw, beuler, ...)");
    PetscCall(KSPCreate(PETSC_COMM_WORLD, &ksp));
    PetscCall(KSPSetType(ksp, KSPPREONLY));
    PC pc;
    PetscCall(KSPGetPC(ksp, &pc));
    PetscCall(PCSetType(pc, PCLU));
  }
  for (PetscReal dt : stage_dt) {
    const PetscReal shift = 1 / (gamma * dt);
    PetscCall(TSComputeIJacobian(ts, t, Y, zero, shift, A, B, PETSC_TRUE));
    PetscCall(KSPSetOperators(ksp, A, B));
    const auto stage = [&](Vec x, Vec y) -> PetscErrorCode {
      PetscFunctionBeginUser;
      PetscCall(jacobian(x, jv));
      PetscCall(KSPSolve(ksp, jv, y));
      PetscCall(VecScale(y, 1 / gamma));
      PetscFunctionReturn(0);
    };
    PetscCall(PowerIteration(iterations, v, w, stage, modulus, rayleigh));
    // The other end of the spectrum: the same iteration on S - rayleigh I.
    PetscReal shifted_modulus = 0, shifted = 0;
    const auto shifted_stage = [&](Vec x, Vec y) -> PetscErrorCode {
      PetscFunctionBeginUser;
      PetscCall(stage(x, y));
      PetscCall(VecAXPY(y, -rayleigh, x));
      PetscFunctionReturn(0);
    };
    PetscCall(PowerIteration(iterations, v, w, shifted_stage, shifted_modulus, shifted));
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "stage operator at dt = %.3e s (gamma %.4f): largest |mu| = %.4f "
                          "(Rayleigh quotient %+.4f); at the other end mu = %+.4f\n",
                          (double)dt, (double)gamma, (double)modulus, (double)rayleigh,
                          (double)(shifted + rayleigh)));
  }
  if (!stage_dt.empty()) PetscCall(KSPDestroy(&ksp));
  for (Vec *x : {&E0, &E1, &Yp, &v, &w, &zero, &jv}) PetscCall(VecDestroy(x));
  PetscCall(sim.Destroy());
  PetscFunctionReturn(0);
}

} // namespace

int main(int argc, char **argv) {
  PetscInt iterations = 200, nstage = 16;
  PetscReal eps = 1e-7, gamma = 1 - 1 / std::sqrt(2.0), stage_dt[16];
  PetscBool staged;
  PetscCall(PetscInitialize(&argc, &argv, nullptr,
                            "The stiffest mode of the explicitly integrated right-hand side at a "
                            "scene's state.\n"));
  PetscOptionsBegin(PETSC_COMM_WORLD, "modes_", "Stiffest explicit mode", "explicit_modes");
  PetscCall(PetscOptionsInt("-iterations", "Power iterations", "explicit_modes", iterations,
                            &iterations, nullptr));
  PetscCall(PetscOptionsReal("-eps", "Finite-difference step (um; quaternion units)",
                             "explicit_modes", eps, &eps, nullptr));
  PetscCall(PetscOptionsRealArray("-stage_dt",
                                  "Steps (s) at which to find the largest eigenvalue of the split "
                                  "W-method's stage operator (I - gamma dt J_L)^-1 dt J_E",
                                  "explicit_modes", stage_dt, &nstage, &staged));
  PetscCall(PetscOptionsReal("-gamma",
                             "Diagonal coefficient gamma of the W-method (2m: 1 - 1/sqrt 2)",
                             "explicit_modes", gamma, &gamma, nullptr));
  PetscOptionsEnd();
  if (!staged) nstage = 0;
  PetscCheck(iterations >= 1 && eps > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-modes_iterations must be >= 1 and -modes_eps > 0, got %" PetscInt_FMT " and %g",
             iterations, (double)eps);
  PetscCall(Run(iterations, eps, std::vector<PetscReal>(stage_dt, stage_dt + nstage), gamma));
  PetscCall(PetscFinalize());
  return 0;
}
