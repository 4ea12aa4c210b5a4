// Exact FFT solver of the shifted periodic Poisson problem on the cell grid (DESIGN.md section 3):
//
//   (sigma I - L) x = b,  L = 7-point periodic Laplacian with spacing h.
//
// The discrete Fourier modes diagonalize every periodic difference operator of the MAC grid:
// with theta_d = 2 pi k_d / N_d, a shift x_{i+1} becomes e^{i theta} X_k, so
//   d^+ -> (e^{i theta} - 1)/h,  d^- -> (1 - e^{-i theta})/h,  L -> -sum_d 4 sin^2(theta_d/2)/h^2,
// and X_k = B_k / (sigma + sum_d 4 sin^2(theta_d/2)/h^2), with X_0 = 0 when sigma = 0 (mean(x) = 0,
// the constant part of b is dropped). The result is the solution of the discrete operator to
// round-off, so this is the reference for the Krylov solvers.
//
// Transforms go through PETSc's FFTW interface (MATFFTW, real-to-complex). FFTW arrays are in
// C order of dims (N_z, N_y, N_x), x fastest, i.e. the DMDA natural ordering. On one rank the
// real input is read unpadded from the start of its Vec; in parallel it is distributed in slabs of
// z-planes and its x-rows are padded to 2 (N_x/2 + 1) reals; the complex output has the same
// z-slabs with N_x/2 + 1 complex entries per x-row. The slab of each rank is read off the ownership
// ranges of the FFTW vectors. One VecScatter, built at setup, maps the PETSc-ordered cell Vec
// straight into the padded FFTW input (composing the DMDA application ordering with the padding),
// and back with SCATTER_REVERSE.
#include "fluid.hpp"

#include <petscao.h>

#include <cmath>
#include <vector>

namespace flagella {

class FftTransform {
public:
  PetscErrorCode Create(const Grid &grid);
  PetscErrorCode Solve(PetscReal sigma, Vec b, Vec x);
  PetscErrorCode Destroy();

private:
  Mat fft_ = nullptr;
  Vec in_ = nullptr, out_ = nullptr;
  VecScatter to_fftw_ = nullptr;
  std::vector<PetscReal> minus_symbol_; // sum_d 4 sin^2(theta_d/2)/h^2 per local complex entry
  PetscReal scale_ = 1;                 // 1/N: FFTW's backward transform is unnormalized
};

PetscErrorCode FftTransform::Create(const Grid &grid) {
  const PetscInt nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
  const PetscInt dims[3] = {nz, ny, nx};
  const PetscInt ncx = nx / 2 + 1; // complex entries per x-row
  PetscInt in_size, lo, hi, out_size, clo, chi;
  AO ao;
  Vec cell;
  IS from, to;

  PetscFunctionBeginUser;
  scale_ = 1.0 / grid.total_cells();
  PetscCall(MatCreateFFT(grid.comm, 3, dims, MATFFTW, &fft_));
  PetscCall(MatCreateVecsFFTW(fft_, &in_, &out_, nullptr));

  // Real input: serial FFTW reads the first N entries unpadded (x-rows of nx reals); in
  // parallel each rank holds a z-slab of x-rows padded to 2 ncx reals.
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(grid.comm, &size));
  const PetscInt row = size == 1 ? nx : 2 * ncx;
  PetscCall(VecGetSize(in_, &in_size));
  PetscCheck(in_size >= nz * ny * row, grid.comm, PETSC_ERR_LIB,
             "Unexpected FFTW input size %" PetscInt_FMT " for a %" PetscInt_FMT " x %" PetscInt_FMT
             " x %" PetscInt_FMT " grid",
             in_size, nx, ny, nz);
  PetscCall(VecGetOwnershipRange(in_, &lo, &hi));
  if (size == 1) hi = nz * ny * row;
  PetscCheck(lo % (ny * row) == 0 && hi % (ny * row) == 0, PETSC_COMM_SELF, PETSC_ERR_LIB,
             "FFTW input ownership [%" PetscInt_FMT ", %" PetscInt_FMT ") is not a z-slab", lo, hi);
  const PetscInt z0 = lo / (ny * row), z1 = hi / (ny * row);
  std::vector<PetscInt> natural, padded;
  natural.reserve((z1 - z0) * ny * nx);
  padded.reserve((z1 - z0) * ny * nx);
  for (PetscInt k = z0; k < z1; ++k)
    for (PetscInt j = 0; j < ny; ++j)
      for (PetscInt i = 0; i < nx; ++i) {
        natural.push_back(i + nx * (j + ny * k));
        padded.push_back(lo + ((k - z0) * ny + j) * row + i);
      }
  PetscCall(DMDAGetAO(grid.cell, &ao));
  PetscCall(AOApplicationToPetsc(ao, (PetscInt)natural.size(), natural.data()));
  PetscCall(ISCreateGeneral(grid.comm, (PetscInt)natural.size(), natural.data(), PETSC_COPY_VALUES,
                            &from));
  PetscCall(
      ISCreateGeneral(grid.comm, (PetscInt)padded.size(), padded.data(), PETSC_COPY_VALUES, &to));
  PetscCall(DMGetGlobalVector(grid.cell, &cell));
  PetscCall(VecScatterCreate(cell, from, in_, to, &to_fftw_));
  PetscCall(DMRestoreGlobalVector(grid.cell, &cell));
  PetscCall(ISDestroy(&from));
  PetscCall(ISDestroy(&to));

  // Complex output: z-slabs of ny x ncx complex numbers (interleaved re, im).
  PetscCall(VecGetSize(out_, &out_size));
  PetscCheck(out_size == 2 * nz * ny * ncx, grid.comm, PETSC_ERR_LIB,
             "Unexpected FFTW output size %" PetscInt_FMT, out_size);
  PetscCall(VecGetOwnershipRange(out_, &clo, &chi));
  PetscCheck(clo % (2 * ny * ncx) == 0 && chi % (2 * ny * ncx) == 0, PETSC_COMM_SELF, PETSC_ERR_LIB,
             "FFTW output ownership [%" PetscInt_FMT ", %" PetscInt_FMT ") is not a z-slab", clo,
             chi);
  const PetscInt c0 = clo / (2 * ny * ncx), c1 = chi / (2 * ny * ncx);
  const auto s2 = [](PetscInt k, PetscInt n) {
    const PetscReal s = std::sin(PETSC_PI * k / n);
    return 4 * s * s;
  };
  const PetscReal ih2 = 1 / (grid.h * grid.h);
  minus_symbol_.clear();
  minus_symbol_.reserve((c1 - c0) * ny * ncx);
  for (PetscInt k = c0; k < c1; ++k)
    for (PetscInt j = 0; j < ny; ++j)
      for (PetscInt i = 0; i < ncx; ++i)
        minus_symbol_.push_back((s2(i, nx) + s2(j, ny) + s2(k, nz)) * ih2);

  // PETSc creates the FFTW plans at the first transform: do it now, so solves only execute them.
  PetscCall(VecSet(in_, 0));
  PetscCall(MatMult(fft_, in_, out_));
  PetscCall(MatMultTranspose(fft_, out_, in_));
  PetscFunctionReturn(0);
}

PetscErrorCode FftTransform::Solve(PetscReal sigma, Vec b, Vec x) {
  PetscScalar *a;

  PetscFunctionBeginUser;
  PetscCall(VecScatterBegin(to_fftw_, b, in_, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(to_fftw_, b, in_, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(MatMult(fft_, in_, out_));
  PetscCall(VecGetArray(out_, &a));
  for (size_t e = 0; e < minus_symbol_.size(); ++e) {
    const PetscReal d = sigma + minus_symbol_[e];
    const PetscReal factor = d == 0 ? 0 : scale_ / d;
    a[2 * e] *= factor;
    a[2 * e + 1] *= factor;
  }
  PetscCall(VecRestoreArray(out_, &a));
  PetscCall(MatMultTranspose(fft_, out_, in_));
  PetscCall(VecScatterBegin(to_fftw_, in_, x, INSERT_VALUES, SCATTER_REVERSE));
  PetscCall(VecScatterEnd(to_fftw_, in_, x, INSERT_VALUES, SCATTER_REVERSE));
  PetscFunctionReturn(0);
}

PetscErrorCode FftTransform::Destroy() {
  PetscFunctionBeginUser;
  PetscCall(VecScatterDestroy(&to_fftw_));
  PetscCall(VecDestroy(&in_));
  PetscCall(VecDestroy(&out_));
  PetscCall(MatDestroy(&fft_));
  PetscFunctionReturn(0);
}

namespace {

class FftPoissonSolver final : public PeriodicPoissonSolver {
public:
  FftPoissonSolver(FftTransform *fft, PetscReal sigma) : fft_(fft), sigma_(sigma) {}
  PetscErrorCode Solve(Vec b, Vec x) override { return fft_->Solve(sigma_, b, x); }
  PetscErrorCode Destroy() override { return 0; }

private:
  FftTransform *fft_;
  PetscReal sigma_;
};

} // namespace

PetscErrorCode FftTransformCreate(const Grid &grid, FftTransform *&fft) {
  PetscFunctionBeginUser;
  fft = new FftTransform;
  PetscCall(fft->Create(grid));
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

} // namespace flagella
