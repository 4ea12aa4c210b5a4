// The benchmarks' reference outside our code: three real-to-complex and three complex-to-real
// transforms of one grid through FFTW directly, nothing else. Out of place, FFTW_MEASURE plans
// made before timing; on several ranks FFTW's MPI transforms of z-slabs with the spectrum left
// transposed (FFTW_MPI_TRANSPOSED_OUT/IN, FFTW's fastest distributed layout); `threads` FFTW
// threads per rank.
#pragma once

#include "fluid.hpp"

#include <fftw3-mpi.h>

#include <algorithm>
#include <vector>

namespace flagella {

// Median over `repeats` rounds of 3 r2c + 3 c2r on an n[0] x n[1] x n[2] grid (x fastest), the
// maximum over the ranks of comm.
inline PetscErrorCode FftwReferenceTime(MPI_Comm comm, std::array<PetscInt, 3> n, PetscInt threads,
                                        PetscInt repeats, double &seconds) {
  PetscMPIInt size;
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  FftwInitialize();
  fftw_plan_with_nthreads((int)threads);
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
  std::vector<double *> in(3), out(3);
  std::vector<fftw_complex *> spectrum(3);
  std::vector<fftw_plan> forward(3), backward(3);
  for (int c = 0; c < 3; ++c) {
    in[c] = fftw_alloc_real(real_size);
    out[c] = fftw_alloc_real(real_size);
    spectrum[c] = fftw_alloc_complex(complex_size);
    if (size > 1) {
      forward[c] = fftw_mpi_plan_dft_r2c(3, dims, in[c], spectrum[c], comm,
                                         FFTW_MEASURE | FFTW_MPI_TRANSPOSED_OUT);
      backward[c] = fftw_mpi_plan_dft_c2r(3, dims, spectrum[c], out[c], comm,
                                          FFTW_MEASURE | FFTW_MPI_TRANSPOSED_IN);
    } else {
      const int d[3] = {(int)dims[0], (int)dims[1], (int)dims[2]};
      forward[c] = fftw_plan_dft_r2c(3, d, in[c], spectrum[c], FFTW_MEASURE);
      backward[c] = fftw_plan_dft_c2r(3, d, spectrum[c], out[c], FFTW_MEASURE);
    }
    for (ptrdiff_t i = 0; i < real_size; ++i) in[c][i] = (double)((i * 7919 + c) % 1009) / 1009;
  }
  std::vector<double> times;
  for (PetscInt r = 0; r <= repeats; ++r) { // round 0 is untimed
    PetscCallMPI(MPI_Barrier(comm));
    const double t0 = MPI_Wtime();
    for (int c = 0; c < 3; ++c) fftw_execute(forward[c]);
    for (int c = 0; c < 3; ++c) fftw_execute(backward[c]);
    if (r > 0) times.push_back(MPI_Wtime() - t0);
  }
  for (int c = 0; c < 3; ++c) {
    fftw_destroy_plan(forward[c]);
    fftw_destroy_plan(backward[c]);
    fftw_free(in[c]);
    fftw_free(out[c]);
    fftw_free(spectrum[c]);
  }
  std::sort(times.begin(), times.end());
  seconds = times[times.size() / 2];
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &seconds, 1, MPI_DOUBLE, MPI_MAX, comm));
  PetscFunctionReturn(0);
}

} // namespace flagella
