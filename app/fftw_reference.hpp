// The benchmarks' reference outside our code: three real-to-complex and three complex-to-real
// transforms of one grid through FFTW directly, nothing else. Out of place, plans made before
// timing with the FFT path's planner rigor (-fft_plan_rigor); on several ranks FFTW's MPI
// transforms of z-slabs with the spectrum left transposed (FFTW_MPI_TRANSPOSED_OUT/IN, FFTW's
// fastest distributed layout); -fft_threads FFTW threads per rank. Rounds are meant to alternate
// with the timed solves, so that both see the same state of the machine.
#pragma once

#include "fluid/fluid.hpp"

#include <fftw3-mpi.h>

#include <algorithm>
#include <vector>

namespace flagella {

class FftwReference {
public:
  // An n[0] x n[1] x n[2] grid (x fastest) on comm.
  PetscErrorCode Create(MPI_Comm comm, std::array<PetscInt, 3> n, const FluidParams &params) {
    PetscMPIInt size;
    PetscFunctionBeginUser;
    comm_ = comm;
    PetscCallMPI(MPI_Comm_size(comm, &size));
    FftwInitialize();
    fftw_plan_with_nthreads((int)params.fft_threads);
    const unsigned flags = FftPlannerFlag(params.fft_rigor);
    const ptrdiff_t dims[3] = {n[2], n[1], n[0]}, cdims[3] = {n[2], n[1], n[0] / 2 + 1};
    ptrdiff_t complex_size, real_size, local_n0, local_0, local_n1, local_1;
    if (size > 1) {
      complex_size =
          fftw_mpi_local_size_transposed(3, cdims, comm, &local_n0, &local_0, &local_n1, &local_1);
      real_size = 2 * complex_size;
    } else {
      complex_size = cdims[0] * cdims[1] * cdims[2];
      real_size = dims[0] * dims[1] * dims[2];
    }
    for (int c = 0; c < 3; ++c) {
      in_[c] = fftw_alloc_real(real_size);
      out_[c] = fftw_alloc_real(real_size);
      spectrum_[c] = fftw_alloc_complex(complex_size);
      if (size > 1) {
        forward_[c] = fftw_mpi_plan_dft_r2c(3, dims, in_[c], spectrum_[c], comm,
                                            flags | FFTW_MPI_TRANSPOSED_OUT);
        backward_[c] = fftw_mpi_plan_dft_c2r(3, dims, spectrum_[c], out_[c], comm,
                                             flags | FFTW_MPI_TRANSPOSED_IN);
      } else {
        const int d[3] = {(int)dims[0], (int)dims[1], (int)dims[2]};
        forward_[c] = fftw_plan_dft_r2c(3, d, in_[c], spectrum_[c], flags);
        backward_[c] = fftw_plan_dft_c2r(3, d, spectrum_[c], out_[c], flags);
      }
      for (ptrdiff_t i = 0; i < real_size; ++i) in_[c][i] = (double)((i * 7919 + c) % 1009) / 1009;
    }
    double untimed;
    PetscCall(Round(untimed));
    PetscFunctionReturn(0);
  }
  // The time of one round of 3 r2c + 3 c2r, the maximum over the ranks.
  PetscErrorCode Round(double &seconds) {
    PetscFunctionBeginUser;
    PetscCallMPI(MPI_Barrier(comm_));
    const double t0 = MPI_Wtime();
    for (fftw_plan p : forward_) fftw_execute(p);
    for (fftw_plan p : backward_) fftw_execute(p);
    seconds = MPI_Wtime() - t0;
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &seconds, 1, MPI_DOUBLE, MPI_MAX, comm_));
    PetscFunctionReturn(0);
  }
  void Destroy() {
    for (int c = 0; c < 3; ++c) {
      fftw_destroy_plan(forward_[c]);
      fftw_destroy_plan(backward_[c]);
      fftw_free(in_[c]);
      fftw_free(out_[c]);
      fftw_free(spectrum_[c]);
    }
  }

private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  std::array<double *, 3> in_{}, out_{};
  std::array<fftw_complex *, 3> spectrum_{};
  std::array<fftw_plan, 3> forward_{}, backward_{};
};

inline double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

} // namespace flagella
