// Local drag model of the rods and its time integration with PETSc TS (see rod_drag.hpp):
//   dX_k/dt = f_k / (zeta_t ds),  q_k' = 1/2 (0, n_k / (zeta_r ds)) q_k,  node 0 by the motor.
#include "rod/rod_drag.hpp"

#include <cmath>

namespace flagella {

namespace {

PetscErrorCode RHSFunction(TS, PetscReal t, Vec Y, Vec Ydot, void *ctx) {
  const LocalDragProblem *c = static_cast<const LocalDragProblem *>(ctx);
  PetscFunctionBeginUser;
  PetscCall(LocalDragRHS(*c->rods, *c->drag, t, Y, Ydot));
  PetscFunctionReturn(0);
}

PetscErrorCode ColoringFunction(void *, Vec Y, Vec Ydot, void *ctx) {
  const LocalDragProblem *c = static_cast<const LocalDragProblem *>(ctx);
  PetscFunctionBeginUser;
  if (c->function)
    PetscCall(c->function(c->context, c->t, Y, Ydot));
  else
    PetscCall(LocalDragRHS(*c->rods, *c->drag, c->t, Y, Ydot));
  PetscFunctionReturn(0);
}

PetscErrorCode RHSJacobian(TS, PetscReal t, Vec Y, Mat A, Mat B, void *ctx) {
  PetscFunctionBeginUser;
  PetscCall(LocalDragComputeJacobian(*static_cast<LocalDragProblem *>(ctx), t, Y, B));
  if (A != B) {
    PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
  }
  PetscFunctionReturn(0);
}

// The Jacobian pattern: within a rod, node k's 7 unknowns couple to those of k-1, k, k+1.
PetscErrorCode CreateJacobianPattern(MPI_Comm comm, const RodSet &rods, Mat *J) {
  const PetscInt n = kRodNodeDof * rods.NumNodes();
  PetscFunctionBeginUser;
  PetscCall(MatCreate(comm, J));
  PetscCall(MatSetSizes(*J, n, n, n, n));
  PetscCall(MatSetType(*J, MATAIJ));
  PetscCall(MatSeqAIJSetPreallocation(*J, 3 * kRodNodeDof, nullptr));
  PetscCall(MatMPIAIJSetPreallocation(*J, 3 * kRodNodeDof, nullptr, 0, nullptr));
  const PetscScalar zeros[3 * kRodNodeDof * kRodNodeDof] = {};
  for (std::size_t r = 0; r < rods.rods.size(); ++r) {
    const PetscInt M = rods.rods[r].M;
    for (PetscInt k = 0; k < M; ++k) {
      PetscInt rows[kRodNodeDof], cols[3 * kRodNodeDof], ncols = 0;
      for (PetscInt d = 0; d < kRodNodeDof; ++d) rows[d] = kRodNodeDof * (rods.offset[r] + k) + d;
      // A load-dependent motor node turns against node 1, whose rate depends on node 2.
      const PetscInt last = k == 0 && !rods.rods[r].motor->Prescribed() ? 2 : k + 1;
      for (PetscInt j = std::max<PetscInt>(k - 1, 0); j <= std::min<PetscInt>(last, M - 1); ++j) {
        for (PetscInt d = 0; d < kRodNodeDof; ++d) {
          cols[ncols++] = kRodNodeDof * (rods.offset[r] + j) + d;
        }
      }
      PetscCall(MatSetValues(*J, kRodNodeDof, rows, ncols, cols, zeros, INSERT_VALUES));
    }
  }
  PetscCall(MatAssemblyBegin(*J, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(*J, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

} // namespace

PetscErrorCode LocalDragFromOptions(MPI_Comm comm, LocalDrag &drag) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, "drag_", "Local drag model (-fluid_model none)", "Rod");
  PetscCall(PetscOptionsReal("-translational",
                             "Translational drag per unit length zeta_t (g/(um s)): "
                             "dX/dt = f/(zeta_t ds)",
                             "LocalDragFromOptions", drag.zeta_t, &drag.zeta_t, nullptr));
  PetscCall(PetscOptionsReal("-rotational",
                             "Rotational drag per unit length zeta_r (g um/s): "
                             "omega = n/(zeta_r ds)",
                             "LocalDragFromOptions", drag.zeta_r, &drag.zeta_r, nullptr));
  PetscOptionsEnd();
  PetscCheck(std::isfinite(drag.zeta_t) && drag.zeta_t > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-drag_translational must be positive, got %g", (double)drag.zeta_t);
  PetscCheck(std::isfinite(drag.zeta_r) && drag.zeta_r > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-drag_rotational must be positive, got %g", (double)drag.zeta_r);
  PetscFunctionReturn(0);
}

PetscErrorCode LocalDragRHS(const RodSet &rods, const LocalDrag &drag, PetscReal t, Vec Y,
                            Vec Ydot) {
  std::vector<RodNodes> nodes;
  PetscFunctionBeginUser;
  PetscCall(RodStateGetNodes(rods, Y, nodes));
  std::vector<RodLoads> loads(nodes.size());
  for (std::size_t r = 0; r < nodes.size(); ++r) {
    loads[r].Resize(nodes[r].size());
    loads[r].SetZero();
    AddElasticLoads(rods.rods[r].material, rods.rods[r].ds, nodes[r], loads[r]);
  }
  PetscCall(LocalDragRates(rods, drag, t, nodes, loads, Ydot));
  PetscFunctionReturn(0);
}

Eigen::Vector3d NodeAngularVelocity(const LocalDrag &drag, PetscReal ds,
                                    const Eigen::Quaterniond &q, const Eigen::Vector3d &n) {
  const Eigen::Vector3d D3 = TriadFromQuaternion(q).col(2);
  const Eigen::Vector3d n_slip = drag.axial_rotation ? Eigen::Vector3d(n.dot(D3) * D3) : n;
  return n_slip / (drag.zeta_r * ds) + drag.mobility_r * n;
}

PetscErrorCode LocalDragRates(const RodSet &rods, const LocalDrag &drag, PetscReal t,
                              const std::vector<RodNodes> &nodes,
                              const std::vector<RodLoads> &loads, Vec Ydot,
                              const std::vector<RodLoads> *slip_only) {
  PetscFunctionBeginUser;
  std::vector<RodNodes> rates(nodes.size());
  for (std::size_t r = 0; r < nodes.size(); ++r) {
    const RodParams &p = rods.rods[r];
    const std::size_t M = nodes[r].size();
    rates[r].X.resize(M);
    rates[r].q.resize(M);
    std::vector<Eigen::Vector3d> omega(M);
    // Node 0 last: a load-dependent motor turns against node 1 (motor.hpp).
    for (std::size_t k = M; k-- > 0;) {
      Eigen::Vector3d V = Eigen::Vector3d::Zero();
      const Eigen::Vector3d &a = p.motor->Axis(), &n = loads[r].n[k];
      if (k == 0 && p.motor->Prescribed())
        omega[k] = p.motor->AngularVelocity(t);
      else if (k == 0)
        omega[k] = p.motor->NodeRate(-n.dot(a), drag.axial_rotation ? 0 : omega[1].dot(a),
                                     drag.zeta_r * p.ds) *
                   a;
      else {
        omega[k] = NodeAngularVelocity(drag, p.ds, nodes[r].q[k], n);
        V = loads[r].f[k] * (1 / (drag.zeta_t * p.ds) + drag.mobility_t);
        if (slip_only) V += (*slip_only)[r].f[k] / (drag.zeta_t * p.ds);
      }
      rates[r].X[k] = V;
      const Eigen::Vector4d qdot = QuaternionRate(omega[k], nodes[r].q[k]);
      rates[r].q[k] = Eigen::Quaterniond(qdot[0], qdot[1], qdot[2], qdot[3]);
    }
  }
  PetscCall(RodStateSetNodes(rods, rates, Ydot));
  PetscFunctionReturn(0);
}

PetscErrorCode LocalDragPostStep(TS ts) {
  LocalDragProblem *c;
  Vec Y;
  PetscReal t;
  PetscFunctionBeginUser;
  PetscCall(TSGetApplicationContext(ts, &c));
  PetscCall(TSGetSolution(ts, &Y));
  PetscCall(TSGetTime(ts, &t));
  PetscCall(RodStateNormalizeAndImposeMotors(*c->rods, t, Y));
  PetscFunctionReturn(0);
}

PetscErrorCode LocalDragCreateJacobian(MPI_Comm comm, LocalDragProblem &problem) {
  ISColoring iscoloring;
  PetscFunctionBeginUser;
  PetscCall(CreateJacobianPattern(comm, *problem.rods, &problem.J));
  // Unknown d of node k of any rod gets colour (k mod 3) 7 + d: columns of one colour share no
  // row of the pattern within a rod, and the function does not couple rods.
  const RodSet &rods = *problem.rods;
  ISColoringValue *colors;
  PetscCall(PetscMalloc1(kRodNodeDof * rods.NumNodes(), &colors));
  for (std::size_t r = 0; r < rods.rods.size(); ++r)
    for (PetscInt k = 0; k < rods.rods[r].M; ++k)
      for (PetscInt d = 0; d < kRodNodeDof; ++d)
        colors[kRodNodeDof * (rods.offset[r] + k) + d] =
            (ISColoringValue)((k % 3) * kRodNodeDof + d);
  PetscCall(ISColoringCreate(comm, 3 * kRodNodeDof, kRodNodeDof * rods.NumNodes(), colors,
                             PETSC_OWN_POINTER, &iscoloring));
  PetscCall(MatFDColoringCreate(problem.J, iscoloring, &problem.fdc));
  PetscCall(MatFDColoringSetFunction(problem.fdc,
                                     reinterpret_cast<PetscErrorCode (*)(void)>(
                                         reinterpret_cast<void (*)(void)>(ColoringFunction)),
                                     &problem));
  PetscCall(MatFDColoringSetFromOptions(problem.fdc));
  PetscCall(MatFDColoringSetUp(problem.J, iscoloring, problem.fdc));
  PetscCall(ISColoringDestroy(&iscoloring));
  PetscFunctionReturn(0);
}

PetscErrorCode LocalDragComputeJacobian(LocalDragProblem &problem, PetscReal t, Vec Y, Mat B) {
  PetscFunctionBeginUser;
  problem.t = t;
  PetscCall(MatFDColoringApply(B, problem.fdc, Y, nullptr));
  PetscFunctionReturn(0);
}

PetscErrorCode LocalDragSetRHSJacobian(TS ts, LocalDragProblem &problem) {
  PetscFunctionBeginUser;
  PetscCall(LocalDragCreateJacobian(PetscObjectComm((PetscObject)ts), problem));
  PetscCall(TSSetRHSJacobian(ts, problem.J, problem.J, RHSJacobian, &problem));
  PetscFunctionReturn(0);
}

PetscErrorCode LocalDragSetUpTS(TS ts, LocalDragProblem &problem) {
  PetscFunctionBeginUser;
  PetscCall(LocalDragSetRHSJacobian(ts, problem));
  PetscCall(TSSetApplicationContext(ts, &problem));
  PetscCall(TSSetProblemType(ts, TS_NONLINEAR));
  PetscCall(TSSetRHSFunction(ts, nullptr, RHSFunction, &problem));
  PetscCall(TSSetPostStep(ts, LocalDragPostStep));
  PetscFunctionReturn(0);
}

PetscErrorCode LocalDragProblemDestroy(LocalDragProblem &problem) {
  PetscFunctionBeginUser;
  PetscCall(MatFDColoringDestroy(&problem.fdc));
  PetscCall(MatDestroy(&problem.J));
  PetscFunctionReturn(0);
}

PetscErrorCode RodRelax(const RodSet &rods, const LocalDrag &drag, Vec Y, const char *prefix,
                        PetscReal *final_time, PetscInt *steps) {
  MPI_Comm comm = PetscObjectComm((PetscObject)Y);
  LocalDragProblem problem;
  problem.rods = &rods;
  problem.drag = &drag;
  TS ts;
  TSAdapt adapt;
  TSConvergedReason reason;
  PetscReal t_end;
  PetscFunctionBeginUser;
  PetscCall(RodStateNormalizeAndImposeMotors(rods, 0, Y));
  PetscCall(TSCreate(comm, &ts));
  PetscCall(TSSetOptionsPrefix(ts, prefix));
  PetscCall(LocalDragSetUpTS(ts, problem));
  PetscCall(TSSetType(ts, TSBDF));
  PetscCall(TSSetTime(ts, 0));
  PetscCall(TSSetTimeStep(ts, 1e-4));
  PetscCall(TSSetMaxTime(ts, 1));
  PetscCall(TSSetMaxSteps(ts, PETSC_MAX_INT));
  PetscCall(TSSetExactFinalTime(ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetTolerances(ts, 1e-5, nullptr, 1e-3, nullptr));
  PetscCall(TSSetMaxSNESFailures(ts, -1));
  PetscCall(TSGetAdapt(ts, &adapt));
  PetscCall(TSAdaptSetType(adapt, TSADAPTBASIC));
  PetscCall(TSSetFromOptions(ts));
  PetscCall(TSSolve(ts, Y));
  PetscCall(TSGetConvergedReason(ts, &reason));
  PetscCheck(reason >= 0, comm, PETSC_ERR_NOT_CONVERGED, "rod relaxation failed: %s",
             TSConvergedReasons[reason]);
  PetscCall(TSGetSolveTime(ts, &t_end));
  PetscCall(RodStateNormalizeAndImposeMotors(rods, t_end, Y));
  if (final_time) *final_time = t_end;
  if (steps) PetscCall(TSGetStepNumber(ts, steps));
  PetscCall(TSDestroy(&ts));
  PetscCall(LocalDragProblemDestroy(problem));
  PetscFunctionReturn(0);
}

} // namespace flagella
