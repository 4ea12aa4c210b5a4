// Spreading and interpolation with the IB kernel on the MAC grid (ib_transfer.hpp).
#include "ib/ib_transfer.hpp"

#include "ib/ib_kernel.hpp"

namespace flagella {

namespace {

// Grid coordinate shift of component `comp` of a staggering along direction d.
double Shift(Staggering where, int comp, int d) {
  if (where == Staggering::Cell) return 0.5;
  if (where == Staggering::Face) return d == comp ? 0.0 : 0.5;
  return d == comp ? 0.5 : 0.0;
}

PetscInt Wrap(PetscInt j, PetscInt n) {
  return ((j % n) + n) % n;
}

// Component c of the owned grid point (i, j, k) in the array of a global Vec of grid.vec
// (DMDAVecGetArrayDOF would build pointer arrays as large as the grid at every call).
template <class T> struct OwnedFaces {
  T *a;
  const Grid &g;
  T &operator()(PetscInt i, PetscInt j, PetscInt k, int c) const {
    return a[3 * (((k - g.start[2]) * g.size[1] + (j - g.start[1])) * g.size[0] +
                  (i - g.start[0])) +
             c];
  }
};

// One-dimensional kernel weights of a point along one direction, restricted to the owned
// indices (wrapped periodically).
struct Weights1D {
  static constexpr int max_width = 4 * 8 + 1;
  PetscInt idx[max_width];
  double w[max_width];
  int count = 0;
};

// The weights of the point at grid coordinate xi along direction d: `plain` gets
// phi((j - xi)/m)/m, and `diff` the forward difference phi(j + 1) - phi(j) of the same
// weights (h times d^+ applied to the kernel), on their 4m and 4m + 1 grid points; `diff` may be
// null.
void BuildWeights(const Grid &grid, int m, int d, double xi, Weights1D &plain, Weights1D *diff) {
  double wd[4 * 8];
  const int first = KernelWeights(xi, m, wd);
  const auto owned = [&](PetscInt j) {
    return j >= grid.start[d] && j < grid.start[d] + grid.size[d];
  };
  plain.count = 0;
  for (int l = 0; l < 4 * m; ++l) {
    const PetscInt j = Wrap(first + l, grid.n[d]);
    if (wd[l] == 0 || !owned(j)) continue;
    plain.idx[plain.count] = j;
    plain.w[plain.count++] = wd[l];
  }
  if (!diff) return;
  diff->count = 0;
  for (int l = 0; l <= 4 * m; ++l) {
    const double w = (l < 4 * m ? wd[l] : 0) - (l >= 1 ? wd[l - 1] : 0);
    const PetscInt j = Wrap(first - 1 + l, grid.n[d]);
    if (w == 0 || !owned(j)) continue;
    diff->idx[diff->count] = j;
    diff->w[diff->count++] = w;
  }
}

// Calls body(i, j, k, wx wy wz) over the tensor product of the weights of each direction.
template <class Body>
void ForTensor(const Weights1D &x, const Weights1D &y, const Weights1D &z, Body body) {
  for (int c = 0; c < z.count; ++c)
    for (int b = 0; b < y.count; ++b)
      for (int a = 0; a < x.count; ++a)
        body(x.idx[a], y.idx[b], z.idx[c], x.w[a] * y.w[b] * z.w[c]);
}

// Calls body(i, j, k, weight) for the owned grid points in the support of the kernel at X,
// for component comp; weight is delta_c(x - X) h^3.
template <class Body>
void ForSupport(const Grid &grid, int m, Staggering where, int comp, const Vec3 &X, Body body) {
  Weights1D w[3];
  for (int d = 0; d < 3; ++d)
    BuildWeights(grid, m, d, X[d] / grid.h - Shift(where, comp, d), w[d], nullptr);
  ForTensor(w[0], w[1], w[2], body);
}

} // namespace

PetscErrorCode SpreadPoints(const Grid &grid, int m, Staggering where, const std::vector<Vec3> &X,
                            const std::vector<Vec3> &value, Vec field) {
  PetscScalar *a;
  const double inv_volume = 1 / grid.cell_volume();

  PetscFunctionBeginUser;
  PetscCheck(m >= 1 && m <= 8, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "the kernel width m must be an integer in [1, 8], got %d", m);
  PetscCall(VecGetArray(field, &a));
  const OwnedFaces<PetscScalar> at{a, grid};
  for (size_t k = 0; k < X.size(); ++k)
    for (int comp = 0; comp < 3; ++comp) {
      const double v = value[k][comp] * inv_volume;
      if (v == 0) continue;
      ForSupport(grid, m, where, comp, X[k], [&](PetscInt i, PetscInt j, PetscInt kk, double w) {
        at(i, j, kk, comp) += v * w;
      });
    }
  PetscCall(VecRestoreArray(field, &a));
  PetscFunctionReturn(0);
}

PetscErrorCode InterpolatePoints(const Grid &grid, int m, Staggering where, Vec field,
                                 const std::vector<Vec3> &X, std::vector<Vec3> &out) {
  const PetscScalar *a;

  PetscFunctionBeginUser;
  PetscCheck(m >= 1 && m <= 8, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "the kernel width m must be an integer in [1, 8], got %d", m);
  out.assign(X.size(), Vec3::Zero());
  PetscCall(VecGetArrayRead(field, &a));
  const OwnedFaces<const PetscScalar> at{a, grid};
  for (size_t k = 0; k < X.size(); ++k)
    for (int comp = 0; comp < 3; ++comp) {
      double s = 0;
      ForSupport(grid, m, where, comp, X[k], [&](PetscInt i, PetscInt j, PetscInt kk, double w) {
        s += at(i, j, kk, comp) * w;
      });
      out[k][comp] = s;
    }
  PetscCall(VecRestoreArrayRead(field, &a));
  if (!out.empty())
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, out.data()->data(), (int)(3 * out.size()), MPI_DOUBLE,
                               MPI_SUM, grid.comm));
  PetscFunctionReturn(0);
}

namespace {

// The kernel weights of one point for every term of the face transfer. Along direction d,
// s0 is the kernel on the grid lines x = j h (a-faces along a, edges across their
// direction), s5 on x = (j + 1/2) h, and d0 the forward difference of s0.
//
// For face component a with (a, b, c) cyclic, (C_ef n)_a = d_b^+ n_c - d_c^+ n_b, so
//   spread force   f_a            with s0_a s5_b s5_c
//   spread torque  +n_c / (2h)    with s0_a d0_b s5_c   (n_c lives on c-edges: s0 along a, b)
//                  -n_b / (2h)    with s0_a s5_b d0_c
// and interpolation uses the same weights: the two are adjoint term by term. The d0 weights
// of a point sum to zero over a period, so the torque term adds no net force.
struct PointWeights {
  Weights1D s0[3], s5[3], d0[3];
  PointWeights(const Grid &grid, int m, const Vec3 &X) {
    for (int d = 0; d < 3; ++d) {
      BuildWeights(grid, m, d, X[d] / grid.h, s0[d], &d0[d]);
      BuildWeights(grid, m, d, X[d] / grid.h - 0.5, s5[d], nullptr);
    }
  }
  // Calls body(term, lists): the weight lists of face component a for the force (term
  // 0), the +n_c term (1) and the -n_b term (2), by direction x, y, z.
  template <class Body> void ForTerms(int a, Body body) const {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const Weights1D *force[3], *torque_c[3], *torque_b[3];
    force[a] = torque_c[a] = torque_b[a] = &s0[a];
    force[b] = &s5[b], force[c] = &s5[c];
    torque_c[b] = &d0[b], torque_c[c] = &s5[c];
    torque_b[b] = &s5[b], torque_b[c] = &d0[c];
    body(0, force);
    body(1, torque_c);
    body(2, torque_b);
  }
};

} // namespace

PetscErrorCode IBTransfer::Setup(const Grid &grid, int kernel_width) {
  PetscFunctionBeginUser;
  PetscCheck(kernel_width >= 1 && kernel_width <= 8, grid.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "the kernel width m must be an integer in [1, 8], got %d", kernel_width);
  for (int d = 0; d < 3; ++d)
    PetscCheck(grid.n[d] >= 4 * kernel_width, grid.comm, PETSC_ERR_ARG_INCOMP,
               "-grid_n %" PetscInt_FMT " is too small for -ib_kernel_width %d: the kernel "
               "support (4 m cells) must fit in the periodic box",
               grid.n[d], kernel_width);
  grid_ = &grid;
  m_ = kernel_width;
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::Destroy() {
  PetscFunctionBeginUser;
  buffer_.clear();
  buffer_.shrink_to_fit();
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::Fill(const Vec3 &value, Vec fb) {
  PetscScalar *a;
  PetscInt n;
  PetscFunctionBeginUser;
  PetscCall(VecGetLocalSize(fb, &n));
  PetscCall(VecGetArray(fb, &a));
  for (PetscInt i = 0; i < n; i += 3)
    for (int c = 0; c < 3; ++c) a[i + c] = value[c];
  PetscCall(VecRestoreArray(fb, &a));
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::AddSpread(const std::vector<Vec3> &X, const std::vector<Vec3> &f,
                                     const std::vector<Vec3> &n, Vec fb) {
  PetscScalar *a;
  const Grid &grid = *grid_;
  const double inv_volume = 1 / grid.cell_volume(), half_curl = 0.5 * inv_volume / grid.h;

  PetscFunctionBeginUser;
  PetscCall(VecGetArray(fb, &a));
  const OwnedFaces<PetscScalar> at{a, grid};
  for (size_t k = 0; k < X.size(); ++k) {
    if (f[k].isZero(0) && n[k].isZero(0)) continue;
    const PointWeights weights(grid, m_, X[k]);
    for (int comp = 0; comp < 3; ++comp) {
      const int b = (comp + 1) % 3, c = (comp + 2) % 3;
      const double v[3] = {f[k][comp] * inv_volume, n[k][c] * half_curl, -n[k][b] * half_curl};
      weights.ForTerms(comp, [&](int term, const Weights1D *const *l) {
        if (v[term] == 0) return;
        ForTensor(*l[0], *l[1], *l[2], [&](PetscInt i, PetscInt j, PetscInt kk, double w) {
          at(i, j, kk, comp) += v[term] * w;
        });
      });
    }
  }
  PetscCall(VecRestoreArray(fb, &a));
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::Spread(const std::vector<Vec3> &X, const std::vector<Vec3> &f,
                                  const std::vector<Vec3> &n, Vec fb) {
  PetscFunctionBeginUser;
  PetscCall(Fill(Vec3::Zero(), fb));
  PetscCall(AddSpread(X, f, n, fb));
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::SpreadMeanFree(const std::vector<Vec3> &X, const std::vector<Vec3> &f,
                                          const std::vector<Vec3> &n, Vec fb) {
  PetscFunctionBeginUser;
  // The spread force density of a point has integral f_k (the weights sum to 1 along each
  // direction) and its torque term none, so mean(fb) = sum_k f_k / box volume.
  Vec3 sum = Vec3::Zero();
  for (const auto &fk : f) sum += fk;
  PetscCall(Fill(-sum / (grid_->total_cells() * grid_->cell_volume()), fb));
  PetscCall(AddSpread(X, f, n, fb));
  PetscFunctionReturn(0);
}

PetscErrorCode IBTransfer::Interpolate(Vec u, const std::vector<Vec3> &X, std::vector<Vec3> &U,
                                       std::vector<Vec3> &W) {
  const PetscScalar *a;
  const Grid &grid = *grid_;
  const double half_curl = 0.5 / grid.h;
  const size_t count = X.size();

  PetscFunctionBeginUser;
  buffer_.assign(6 * count, 0);
  PetscCall(VecGetArrayRead(u, &a));
  const OwnedFaces<const PetscScalar> at{a, grid};
  for (size_t k = 0; k < count; ++k) {
    const PointWeights weights(grid, m_, X[k]);
    double *Uk = buffer_.data() + 3 * k, *Wk = buffer_.data() + 3 * (count + k);
    for (int comp = 0; comp < 3; ++comp) {
      const int b = (comp + 1) % 3, c = (comp + 2) % 3;
      weights.ForTerms(comp, [&](int term, const Weights1D *const *l) {
        double s = 0;
        ForTensor(*l[0], *l[1], *l[2], [&](PetscInt i, PetscInt j, PetscInt kk, double w) {
          s += at(i, j, kk, comp) * w;
        });
        if (term == 0)
          Uk[comp] = s;
        else if (term == 1)
          Wk[c] += half_curl * s;
        else
          Wk[b] -= half_curl * s;
      });
    }
  }
  PetscCall(VecRestoreArrayRead(u, &a));
  if (count > 0)
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, buffer_.data(), (int)buffer_.size(), MPI_DOUBLE,
                               MPI_SUM, grid.comm));
  U.resize(count), W.resize(count);
  for (size_t k = 0; k < count; ++k)
    for (int c = 0; c < 3; ++c) {
      U[k][c] = buffer_[3 * k + c];
      W[k][c] = buffer_[3 * (count + k) + c];
    }
  PetscFunctionReturn(0);
}

} // namespace flagella
