add_library(flagella_core
  fluid.cpp
  grid.cpp
  navier_stokes.cpp
  fluid_fft.cpp
  poisson_krylov.cpp
  ib_transfer.cpp
  repulsion.cpp
  near_field.cpp
  vtk_output.cpp
  fluid_output.cpp
  load_laws.cpp
  coupling.cpp
  simulation.cpp
  diagnostics.cpp
  markers.cpp
  simulation_checkpoint.cpp
  motor.cpp
  rod.cpp
  rod_drag.cpp
  rod_kernels.cpp
)
target_include_directories(flagella_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flagella_core PUBLIC
  PkgConfig::PETSC PkgConfig::HDF5 ${FFTW_MPI_LIBRARY} ${FFTW_THREADS_LIBRARY} PkgConfig::FFTW
  OpenMP::OpenMP_CXX MPI::MPI_CXX MPI::MPI_C Eigen3::Eigen
  VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOParallelXML VTK::ParallelMPI)
