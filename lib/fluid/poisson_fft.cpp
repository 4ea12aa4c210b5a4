// Exact FFT solves on the periodic MAC grid (DESIGN.md section 3):
//
//   scalar:     x = (sigma I - L)^+ b                     on cells,
//   projected:  u = scale P (sigma I - L)^+ r,  P = I - G L^+ D   on faces,
//
// with L the 7-point Laplacian, G = d^- and D = sum_a d_a^+. The discrete Fourier modes
// diagonalize every periodic difference operator: with theta_d = 2 pi k_d / N_d a shift
// x_{i+1} becomes e^{i theta} X_k, so d^- -> g = (1 - e^{-i theta})/h, d^+ -> -conj(g) and
// L -> -|kappa|^2 = -sum_d 4 sin^2(theta_d/2)/h^2. Each face component is transformed on its own
// index grid (the DMDA index of a face is that of the cell above it), so its symbol is exactly
// these; then
//   X_k = B_k / (sigma + |kappa|^2),
//   U_k = scale (R_k + g s / |kappa|^2) / (sigma + |kappa|^2),  s = -sum_b conj(g_b) R_b,
// since (P r)_k = R_k - g (L^+ D r)_k and D G = L. At k = 0 (g = 0, |kappa| = 0) the mode is
// R_0 scale/sigma, or dropped for sigma = 0 (mean zero). This is the discrete solution to
// round-off, the same as the composed scalar solves (pressure, then each velocity component).
//
// The transforms are FFTW's, in three stages so that the pointwise pass costs no extra trip
// through memory (it would cost as much as a transform: the spectrum does not fit in cache):
//   1. per z-plane and component, a 2-d real-to-complex transform over (y, x), read straight from
//      the Vec's array (interleaved components, the dof-3 layout of grid.vec) into the spectrum,
//      laid out (z, k_y, component, k_x);
//   2. per k_y-plane: the 1-d transforms along z of every (component, k_x) column, the pointwise
//      operator, and the inverse transforms along z, all while the plane (3 N_z (N_x/2+1)
//      complex numbers, 400 KB at 128^3) is in cache;
//   3. per z-plane and component, the 2-d complex-to-real transform back into the output Vec.
// Each number is read and written by FFTW about as often as by three plain 3-d transforms and
// their inverses, with no copies. Plans are made once, by default with FFTW_PATIENT (FFTW keeps
// the wisdom for the process, so a second solver of the same grid plans at once; -fft_wisdom
// keeps it across runs). On P ranks each owns a z-slab (the layout GridCreate gives the DMDA)
// for stages 1 and 3, and FFTW's MPI transpose moves the spectrum to y-slabs for stage 2 and
// back: two all-to-all exchanges per solve, the same as FFTW's own distributed transforms with a
// transposed spectrum. -fft_threads OpenMP threads share the planes of each stage (and FFTW
// threads the transposes).
#include "fluid/fluid.hpp"

#include <fftw3-mpi.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <string>
#include <vector>

namespace flagella {

unsigned FftPlannerFlag(FftPlanRigor rigor) {
  return rigor == FFT_PLAN_ESTIMATE  ? FFTW_ESTIMATE
         : rigor == FFT_PLAN_MEASURE ? FFTW_MEASURE
                                     : FFTW_PATIENT;
}

void FftwInitialize() {
  static bool done = false;
  if (done) return;
  fftw_init_threads();
  fftw_mpi_init();
  done = true;
}

namespace {

// The symbols of one direction, per wave number index: g = (1 - e^{-i theta})/h and
// |g|^2 = 4 sin^2(theta/2)/h^2.
struct Symbols {
  std::vector<double> re, im, k2;
  Symbols(PetscInt n, PetscInt count, PetscReal h) {
    for (PetscInt k = 0; k < count; ++k) {
      const double theta = 2 * PETSC_PI * k / n;
      re.push_back((1 - std::cos(theta)) / h);
      im.push_back(std::sin(theta) / h);
      const double s = 2 * std::sin(theta / 2) / h;
      k2.push_back(s * s);
    }
  }
};

// The row kernels of the pointwise pass, over k_x in [first, n) of one (k_y, k_z) row with
// interleaved complex values, as free functions with restrict pointers so that they vectorize
// (and get an AVX/FMA clone where the processor has one). Scalar: X = norm B / (sigma + k2).
// Projected: U_a = factor (R_a + g_a t), t = -sum_b conj(g_b) R_b / k2, factor = norm / (sigma +
// k2), with one division for both.
__attribute__((target_clones("fma", "default"))) void ScalarRow(ptrdiff_t first, ptrdiff_t n,
                                                                const double *__restrict kx2,
                                                                double k2yz, double sigma,
                                                                double norm, double *__restrict v) {
  for (ptrdiff_t i = first; i < n; ++i) {
    const double factor = norm / (sigma + kx2[i] + k2yz);
    v[2 * i] *= factor;
    v[2 * i + 1] *= factor;
  }
}

__attribute__((target_clones("fma", "default"))) void
ProjectedRow(ptrdiff_t first, ptrdiff_t n, const double *__restrict gxr,
             const double *__restrict gxi, const double *__restrict kx2, double k2yz, double gyr,
             double gyi, double gzr, double gzi, double sigma, double norm, double *__restrict v0,
             double *__restrict v1, double *__restrict v2) {
  for (ptrdiff_t i = first; i < n; ++i) {
    const double k2 = kx2[i] + k2yz, d = sigma + k2, q = 1 / (k2 * d);
    const double inv_k2 = d * q, factor = norm * k2 * q;
    const double ar = gxr[i], ai = gxi[i];
    const double r0 = v0[2 * i], i0 = v0[2 * i + 1], r1 = v1[2 * i], i1 = v1[2 * i + 1];
    const double r2 = v2[2 * i], i2 = v2[2 * i + 1];
    const double tr = -(ar * r0 + ai * i0 + gyr * r1 + gyi * i1 + gzr * r2 + gzi * i2) * inv_k2;
    const double ti = -(ar * i0 - ai * r0 + gyr * i1 - gyi * r1 + gzr * i2 - gzi * r2) * inv_k2;
    v0[2 * i] = factor * (r0 + ar * tr - ai * ti);
    v0[2 * i + 1] = factor * (i0 + ar * ti + ai * tr);
    v1[2 * i] = factor * (r1 + gyr * tr - gyi * ti);
    v1[2 * i + 1] = factor * (i1 + gyr * ti + gyi * tr);
    v2[2 * i] = factor * (r2 + gzr * tr - gzi * ti);
    v2[2 * i + 1] = factor * (i2 + gzr * ti + gzi * tr);
  }
}

// sum |v_i|^2 over the row's n complex values.
__attribute__((target_clones("fma", "default"))) double RowEnergy(ptrdiff_t n,
                                                                  const double *__restrict v) {
  double e[4] = {0, 0, 0, 0}; // independent partial sums, so that the loop pipelines
  ptrdiff_t i = 0;
  for (; i + 4 <= 2 * n; i += 4)
    for (int j = 0; j < 4; ++j) e[j] += v[i + j] * v[i + j];
  for (; i < 2 * n; ++i) e[0] += v[i] * v[i];
  return (e[0] + e[1]) + (e[2] + e[3]);
}

} // namespace

class FftTransform {
public:
  PetscErrorCode Create(const Grid &grid, const FluidParams &params);
  PetscErrorCode SolveScalar(PetscReal sigma, Vec b, Vec x);
  PetscErrorCode SolveProjected(PetscReal sigma, PetscReal scale, Vec r, Vec u,
                                FftInputMoments *moments);
  PetscErrorCode Destroy();

private:
  // The plans of H interleaved components (1 or 3): stages 1 and 3, the z-transforms of one
  // k_y-plane, and in parallel the transposes z-slabs -> y-slabs and back.
  struct Plans {
    fftw_plan xy_forward = nullptr, xy_backward = nullptr, z_forward = nullptr,
              z_backward = nullptr, to_y = nullptr, to_z = nullptr;
  };
  PetscErrorCode MakePlans(int H, Plans &plans);
  template <int H>
  PetscErrorCode Solve(const Plans &plans, double sigma, double scale, Vec in, Vec out,
                       FftInputMoments *moments);
  // Stage 2 on the k_y-plane `plane` (global index ky, rows of H N_x/2+1 at stride zs).
  template <int H>
  void PlaneOperator(fftw_complex *plane, ptrdiff_t ky, ptrdiff_t zs, double sigma, double norm,
                     double *energy, double *sum) const;

  const Grid *grid_ = nullptr;
  PetscInt threads_ = 1;
  bool parallel_ = false;
  ptrdiff_t ncx_ = 0;               // N_x/2 + 1 complex entries per x-row
  ptrdiff_t nz_local_ = 0;          // owned z-planes of the real data
  ptrdiff_t y0_ = 0, ny_local_ = 0; // owned k_y-planes of the spectrum (all of them serially)
  fftw_complex *slabs_ = nullptr;   // (z, k_y, c, k_x) after stage 1
  fftw_complex *planes_ = nullptr;  // parallel: (k_y, k_z, c, k_x) after the transpose
  int alignment_ = 0;               // fftw_alignment_of the real arrays the plans were made on
  Plans vector_, scalar_;           // H = 3 (made at Create), H = 1 (at first use)
  std::vector<Symbols> symbols_;    // x (k_x < ncx), y, z
  unsigned flags_ = FFTW_PATIENT;   // planner rigor
  std::string wisdom_;              // FFTW wisdom file, or empty
};

PetscErrorCode FftTransform::Create(const Grid &grid, const FluidParams &params) {
  PetscMPIInt size;
  PetscFunctionBeginUser;
  FftwInitialize();
  grid_ = &grid;
  threads_ = params.fft_threads;
  flags_ = FftPlannerFlag(params.fft_rigor);
  wisdom_ = params.fft_wisdom;
  PetscCallMPI(MPI_Comm_size(grid.comm, &size));
  parallel_ = size > 1;
  const PetscInt nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
  ncx_ = nx / 2 + 1;
  symbols_ = {Symbols(nx, ncx_, grid.h), Symbols(ny, ny, grid.h), Symbols(nz, nz, grid.h)};
  ptrdiff_t complex_size = nz * ny * 3 * ncx_;
  nz_local_ = nz, ny_local_ = ny, y0_ = 0;
  if (parallel_) {
    // The transposed matrix is N_z x N_y of rows of 3 (N_x/2+1) complex numbers (as reals).
    const ptrdiff_t n[2] = {nz, ny};
    ptrdiff_t z0;
    const ptrdiff_t reals = fftw_mpi_local_size_many_transposed(
        2, n, 2 * 3 * ncx_, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK, grid.comm, &nz_local_,
        &z0, &ny_local_, &y0_);
    // The DMDA must own exactly FFTW's z-slab, whole x-y planes.
    PetscMPIInt ok = grid.size[0] == nx && grid.size[1] == ny && grid.start[2] == z0 &&
                     grid.size[2] == nz_local_;
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_LAND, grid.comm));
    PetscCheck(ok, grid.comm, PETSC_ERR_ARG_INCOMP,
               "-fluid_solver fft on %d ranks needs every rank to own a z-slab of FFTW's "
               "distribution (blocks of ceil(N_z/ranks) planes); -grid_n with N_z = %" PetscInt_FMT
               " does not give one",
               size, nz);
    complex_size =
        std::max({(reals + 1) / 2, nz_local_ * ny * 3 * ncx_, ny_local_ * nz * 3 * ncx_});
    planes_ = fftw_alloc_complex(complex_size);
  }
  slabs_ = fftw_alloc_complex(complex_size);
  PetscCall(MakePlans(3, vector_));
  PetscFunctionReturn(0);
}

PetscErrorCode FftTransform::MakePlans(int H, Plans &plans) {
  const int nx = (int)grid_->n[0], ny = (int)grid_->n[1], nz = (int)grid_->n[2];
  const int ncx = (int)ncx_;
  PetscMPIInt rank;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_rank(grid_->comm, &rank));
  if (!wisdom_.empty()) { // rank 0 reads the file (if there is one) and shares what it read
    PetscBool exists = PETSC_FALSE;
    if (rank == 0) {
      PetscCall(PetscTestFile(wisdom_.c_str(), 'r', &exists));
      PetscCheck(!exists || fftw_import_wisdom_from_filename(wisdom_.c_str()), PETSC_COMM_SELF,
                 PETSC_ERR_FILE_READ, "-fft_wisdom: %s is not an FFTW wisdom file",
                 wisdom_.c_str());
    }
    if (parallel_) fftw_mpi_broadcast_wisdom(grid_->comm);
  }
  // Planning overwrites its arrays, so stages 1 and 3 are planned on a scratch real array;
  // execution takes the Vecs' arrays, which must have its alignment (checked per call).
  double *scratch = fftw_alloc_real((size_t)H * nx * ny);
  alignment_ = fftw_alignment_of(scratch);
  // Stages 1 and 3 transform one z-plane (the H components) per call, so that the plane stays in
  // cache (faster than one call for the slab at 128^3); several threads take whole planes.
  fftw_plan_with_nthreads(1);
  const fftw_iodim real_to_slab[2] = {{ny, H * nx, H * ncx}, {nx, H, 1}};
  const fftw_iodim slab_to_real[2] = {{ny, H * ncx, H * nx}, {nx, 1, H}};
  const fftw_iodim to_components[1] = {{H, 1, ncx}}, from_components[1] = {{H, ncx, 1}};
  plans.xy_forward =
      fftw_plan_guru_dft_r2c(2, real_to_slab, 1, to_components, scratch, slabs_, flags_);
  plans.xy_backward =
      fftw_plan_guru_dft_c2r(2, slab_to_real, 1, from_components, slabs_, scratch, flags_);
  fftw_free(scratch);
  // Stage 2: one plane's H ncx columns of N_z, in place.
  fftw_complex *plane = parallel_ ? planes_ : slabs_;
  const int zs = parallel_ ? H * ncx : H * ny * ncx;
  const fftw_iodim along_z[1] = {{nz, zs, zs}}, columns[1] = {{H * ncx, 1, 1}};
  plans.z_forward = fftw_plan_guru_dft(1, along_z, 1, columns, plane, plane, FFTW_FORWARD, flags_);
  plans.z_backward =
      fftw_plan_guru_dft(1, along_z, 1, columns, plane, plane, FFTW_BACKWARD, flags_);
  bool ok = plans.xy_forward && plans.xy_backward && plans.z_forward && plans.z_backward;
  if (parallel_) {
    fftw_plan_with_nthreads((int)threads_);
    double *slabs = reinterpret_cast<double *>(slabs_),
           *planes = reinterpret_cast<double *>(planes_);
    plans.to_y =
        fftw_mpi_plan_many_transpose(nz, ny, 2 * H * ncx, FFTW_MPI_DEFAULT_BLOCK,
                                     FFTW_MPI_DEFAULT_BLOCK, slabs, planes, grid_->comm, flags_);
    plans.to_z =
        fftw_mpi_plan_many_transpose(ny, nz, 2 * H * ncx, FFTW_MPI_DEFAULT_BLOCK,
                                     FFTW_MPI_DEFAULT_BLOCK, planes, slabs, grid_->comm, flags_);
    ok = ok && plans.to_y && plans.to_z;
  }
  PetscCheck(ok, grid_->comm, PETSC_ERR_LIB,
             "FFTW could not plan the transforms of a %d x %d x %d grid", nx, ny, nz);
  // The wisdom is written whole under a name of this process, then renamed over the old file, so
  // that runs at once may share it.
  if (!wisdom_.empty()) {
    if (parallel_) fftw_mpi_gather_wisdom(grid_->comm);
    const std::string part = wisdom_ + ".part" + std::to_string(getpid());
    if (rank == 0)
      PetscCheck(fftw_export_wisdom_to_filename(part.c_str()) &&
                     std::rename(part.c_str(), wisdom_.c_str()) == 0,
                 PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "-fft_wisdom: cannot write %s",
                 wisdom_.c_str());
  }
  PetscFunctionReturn(0);
}

// Stage 2 of one plane: the pointwise operator between the z-transforms (see the file comment),
// with FFTW's 1/N normalization folded into norm. With `energy`, it also adds each input
// component's sum of |R_k|^2 over the plane's modes and their conjugates (Parseval), and on the
// plane of k = 0 stores that mode in `sum`. The k = 0 mode is set apart, so that the row
// kernels have no branch.
template <int H>
void FftTransform::PlaneOperator(fftw_complex *plane, ptrdiff_t ky, ptrdiff_t zs, double sigma,
                                 double norm, double *energy, double *sum) const {
  const Symbols &sx = symbols_[0], &sy = symbols_[1], &sz = symbols_[2];
  const PetscInt nx = grid_->n[0], nz = grid_->n[2];
  const double gyr = sy.re[ky], gyi = sy.im[ky];
  // The half spectrum stands for the conjugate modes too, except the k_x = 0 and (N_x even)
  // k_x = N_x/2 columns: sum everything twice, then take those columns off once.
  const ptrdiff_t nyquist = nx % 2 == 0 ? nx / 2 : -1;
  for (ptrdiff_t kz = 0; kz < nz; ++kz) {
    double *v[3];
    for (int a = 0; a < H; ++a) v[a] = reinterpret_cast<double *>(plane + kz * zs + a * ncx_);
    if (energy)
      for (int a = 0; a < H; ++a) {
        double once = v[a][0] * v[a][0] + v[a][1] * v[a][1];
        if (nyquist > 0)
          once +=
              v[a][2 * nyquist] * v[a][2 * nyquist] + v[a][2 * nyquist + 1] * v[a][2 * nyquist + 1];
        energy[a] += 2 * RowEnergy(ncx_, v[a]) - once;
      }
    const double gzr = sz.re[kz], gzi = sz.im[kz], k2yz = sy.k2[ky] + sz.k2[kz];
    ptrdiff_t first = 0;
    if (ky == 0 && kz == 0) { // k = 0: kept scale/sigma times, or dropped for sigma = 0
      const double factor = sigma > 0 ? norm / sigma : 0;
      for (int a = 0; a < H; ++a) {
        if (sum) sum[a] = v[a][0];
        v[a][0] *= factor, v[a][1] *= factor;
      }
      first = 1;
    }
    if (H == 1)
      ScalarRow(first, ncx_, sx.k2.data(), k2yz, sigma, norm, v[0]);
    else
      ProjectedRow(first, ncx_, sx.re.data(), sx.im.data(), sx.k2.data(), k2yz, gyr, gyi, gzr, gzi,
                   sigma, norm, v[0], v[1], v[2]);
  }
}

template <int H>
PetscErrorCode FftTransform::Solve(const Plans &plans, double sigma, double scale, Vec in, Vec out,
                                   FftInputMoments *moments) {
  const PetscScalar *a;
  PetscScalar *b;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(in, &a));
  double *data = const_cast<double *>(a); // r2c out of place leaves its input unchanged
  PetscCheck(fftw_alignment_of(data) == alignment_, PETSC_COMM_SELF, PETSC_ERR_PLIB,
             "FFT input array alignment %d differs from the planned %d", fftw_alignment_of(data),
             alignment_);
  const ptrdiff_t real_plane = H * grid_->n[0] * grid_->n[1], slab_plane = H * grid_->n[1] * ncx_;
  const ptrdiff_t nzl = nz_local_;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (ptrdiff_t z = 0; z < nzl; ++z)
    fftw_execute_dft_r2c(plans.xy_forward, data + z * real_plane, slabs_ + z * slab_plane);
  PetscCall(VecRestoreArrayRead(in, &a));
  if (parallel_) fftw_execute(plans.to_y);

  fftw_complex *planes = parallel_ ? planes_ : slabs_;
  const ptrdiff_t zs = parallel_ ? H * ncx_ : H * grid_->n[1] * ncx_;
  const ptrdiff_t ps = parallel_ ? grid_->n[2] * H * ncx_ : H * ncx_; // from one plane to the next
  const double norm = scale / grid_->total_cells();
  double energy[3] = {0, 0, 0}, sum[3] = {0, 0, 0};
  double *e = moments ? energy : nullptr;
  const ptrdiff_t count = ny_local_, y0 = y0_;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(+ : energy[:3], sum[:3])
  for (ptrdiff_t l = 0; l < count; ++l) {
    fftw_complex *plane = planes + l * ps;
    fftw_execute_dft(plans.z_forward, plane, plane);
    PlaneOperator<H>(plane, y0 + l, zs, sigma, norm, e ? energy : nullptr, sum);
    fftw_execute_dft(plans.z_backward, plane, plane);
  }

  if (parallel_) fftw_execute(plans.to_z);
  PetscCall(VecGetArrayWrite(out, &b));
  PetscCheck(fftw_alignment_of(b) == alignment_, PETSC_COMM_SELF, PETSC_ERR_PLIB,
             "FFT output array alignment %d differs from the planned %d", fftw_alignment_of(b),
             alignment_);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (ptrdiff_t z = 0; z < nzl; ++z)
    fftw_execute_dft_c2r(plans.xy_backward, slabs_ + z * slab_plane, b + z * real_plane);
  PetscCall(VecRestoreArrayWrite(out, &b));
  if (moments) {
    // sum: the k = 0 modes (one rank holds them), energy: N sum |r|^2 per component.
    for (int c = 0; c < H; ++c) moments->sum[c] = sum[c], moments->energy[c] = energy[c];
    PetscCallMPI(
        MPI_Allreduce(MPI_IN_PLACE, moments->sum.data(), 3, MPIU_REAL, MPI_SUM, grid_->comm));
    PetscCallMPI(
        MPI_Allreduce(MPI_IN_PLACE, moments->energy.data(), 3, MPIU_REAL, MPI_SUM, grid_->comm));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FftTransform::SolveScalar(PetscReal sigma, Vec b, Vec x) {
  PetscFunctionBeginUser;
  if (!scalar_.xy_forward) PetscCall(MakePlans(1, scalar_));
  PetscCall(Solve<1>(scalar_, sigma, 1, b, x, nullptr));
  PetscFunctionReturn(0);
}

PetscErrorCode FftTransform::SolveProjected(PetscReal sigma, PetscReal scale, Vec r, Vec u,
                                            FftInputMoments *moments) {
  PetscFunctionBeginUser;
  if (moments) *moments = FftInputMoments();
  PetscCall(Solve<3>(vector_, sigma, scale, r, u, moments));
  PetscFunctionReturn(0);
}

PetscErrorCode FftTransform::Destroy() {
  PetscFunctionBeginUser;
  for (Plans *p : {&vector_, &scalar_}) {
    for (fftw_plan q :
         {p->xy_forward, p->xy_backward, p->z_forward, p->z_backward, p->to_y, p->to_z})
      if (q) fftw_destroy_plan(q);
    *p = Plans();
  }
  fftw_free(slabs_);
  fftw_free(planes_);
  slabs_ = planes_ = nullptr;
  PetscFunctionReturn(0);
}

namespace {

class FftPoissonSolver final : public PeriodicPoissonSolver {
public:
  FftPoissonSolver(FftTransform *fft, PetscReal sigma) : fft_(fft), sigma_(sigma) {}
  PetscErrorCode Solve(Vec b, Vec x) override { return fft_->SolveScalar(sigma_, b, x); }
  PetscErrorCode Destroy() override { return 0; }

private:
  FftTransform *fft_;
  PetscReal sigma_;
};

} // namespace

PetscErrorCode FftTransformCreate(const Grid &grid, const FluidParams &params, FftTransform *&fft) {
  PetscFunctionBeginUser;
  fft = new FftTransform;
  PetscCall(fft->Create(grid, params));
  PetscFunctionReturn(0);
}

PetscErrorCode FftTransformDestroy(FftTransform *&fft) {
  PetscFunctionBeginUser;
  if (fft) {
    PetscCall(fft->Destroy());
    delete fft;
    fft = nullptr;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FftPoissonSolverCreate(FftTransform *fft, PetscReal sigma,
                                      std::unique_ptr<PeriodicPoissonSolver> &solver) {
  PetscFunctionBeginUser;
  PetscCheck(fft, PETSC_COMM_SELF, PETSC_ERR_ARG_NULL, "FFT Poisson solver needs an FftTransform");
  PetscCheck(sigma >= 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "Poisson shift sigma must be >= 0, got %g", (double)sigma);
  solver = std::make_unique<FftPoissonSolver>(fft, sigma);
  PetscFunctionReturn(0);
}

PetscErrorCode FftSolveProjected(FftTransform *fft, PetscReal sigma, PetscReal scale, Vec r, Vec u,
                                 FftInputMoments *moments) {
  PetscFunctionBeginUser;
  PetscCheck(sigma >= 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "FFT solve: shift sigma must be >= 0, got %g", (double)sigma);
  PetscCall(fft->SolveProjected(sigma, scale, r, u, moments));
  PetscFunctionReturn(0);
}

} // namespace flagella
