# One library per layer, each linking only the layers below it, so that an include from a layer
# above fails to link:
#   rod kernels (Eigen) -> rod (PETSc Vec, TS)  \
#   grid (PETSc DMDA) -> fluid (FFTW)            -> ib -> run
#   grid -> io (VTK, HDF5)                       /
# lib/ is the include root of every layer: #include "fluid/fluid.hpp".
add_library(flagella_rod_kernels rod/rod_kernels.cpp rod/diagnostics.cpp)
target_include_directories(flagella_rod_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flagella_rod_kernels PUBLIC Eigen3::Eigen)

add_library(flagella_grid grid/grid.cpp grid/log_stage.cpp)
target_include_directories(flagella_grid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flagella_grid PUBLIC PkgConfig::PETSC MPI::MPI_CXX MPI::MPI_C)

add_library(flagella_fluid fluid/fluid.cpp fluid/poisson_fft.cpp fluid/poisson_krylov.cpp
  fluid/navier_stokes.cpp fluid/fluid_model.cpp)
target_link_libraries(flagella_fluid PUBLIC flagella_grid
  ${FFTW_MPI_LIBRARY} ${FFTW_THREADS_LIBRARY} PkgConfig::FFTW OpenMP::OpenMP_CXX)

add_library(flagella_rod rod/motor.cpp rod/rod.cpp rod/rod_drag.cpp)
target_link_libraries(flagella_rod PUBLIC flagella_rod_kernels PkgConfig::PETSC MPI::MPI_CXX)

add_library(flagella_ib ib/ib_transfer.cpp ib/repulsion.cpp ib/near_field.cpp ib/load_laws.cpp
  ib/coupling.cpp)
target_link_libraries(flagella_ib PUBLIC flagella_fluid flagella_rod)

add_library(flagella_io io/vtk_output.cpp io/fluid_output.cpp io/checkpoint.cpp io/write_file.cpp)
target_link_libraries(flagella_io PUBLIC flagella_grid Eigen3::Eigen PkgConfig::HDF5
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOParallelXML VTK::ParallelMPI)

add_library(flagella_run run/simulation.cpp run/implicit_split.cpp run/run_output.cpp run/markers.cpp
            run/multirate.cpp)
target_link_libraries(flagella_run PUBLIC flagella_ib flagella_io)
