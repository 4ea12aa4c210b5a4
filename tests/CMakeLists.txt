# flagella_add_test(<name> SOURCES <files> LABELS <labels> [NP <ranks>] [ARGS <args>])
# Builds tests/<name> from the sources (with the PETSc-initializing gtest main) and registers
# it with CTest; NP > 1 runs it under mpiexec and adds the label mpi.
add_library(flagella_test_main OBJECT main.cpp)
target_link_libraries(flagella_test_main PUBLIC PkgConfig::PETSC MPI::MPI_CXX GTest::gtest)

# flagella_add_executable(<name> <sources> LINK <libraries>): a test program of the layers it
# links.
function(flagella_add_executable name)
  cmake_parse_arguments(E "" "" "LINK" ${ARGN})
  add_executable(${name} ${E_UNPARSED_ARGUMENTS} $<TARGET_OBJECTS:flagella_test_main>)
  target_link_libraries(${name} PRIVATE ${E_LINK} GTest::gtest)
endfunction()

function(flagella_add_test name)
  cmake_parse_arguments(T "" "NP;EXE" "LABELS;ARGS" ${ARGN})
  if(NOT T_EXE)
    set(T_EXE ${name})
  endif()
  if(T_NP AND T_NP GREATER 1)
    add_test(NAME ${name} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${T_NP}
      $<TARGET_FILE:${T_EXE}> ${T_ARGS})
    list(APPEND T_LABELS mpi)
  else()
    add_test(NAME ${name} COMMAND $<TARGET_FILE:${T_EXE}> ${T_ARGS})
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}"
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
endfunction()

flagella_add_executable(test_grid test_grid.cpp LINK flagella_grid)
flagella_add_test(grid_operators EXE test_grid LABELS unit)
flagella_add_test(grid_operators_np2 EXE test_grid NP 2 LABELS unit)

flagella_add_executable(test_ib test_ib.cpp LINK flagella_ib)
flagella_add_test(ib_transfer EXE test_ib LABELS unit)
flagella_add_test(ib_transfer_np2 EXE test_ib NP 2 LABELS unit)

flagella_add_executable(test_repulsion test_repulsion.cpp LINK flagella_ib)
flagella_add_test(repulsion EXE test_repulsion LABELS unit)

flagella_add_executable(test_rod test_rod_kernels.cpp test_rod.cpp LINK flagella_rod)
target_compile_definitions(test_rod PRIVATE FLAGELLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
flagella_add_test(rod EXE test_rod LABELS unit)

flagella_add_executable(test_vtk_output test_vtk_output.cpp LINK flagella_io VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
flagella_add_test(vtk_output EXE test_vtk_output LABELS unit)

flagella_add_executable(test_fluid test_fluid.cpp LINK flagella_fluid)
# test_fluid in parts, each on 1 and 2 ranks: the named suites, then everything else (so that
# no test falls between the filters; gtest_coverage checks this).
set(fluid_parts stokes_convergence:StokesConvergence.*
    stokes_agreement:StokesAgreement.*:StokesErrors.*:FluidParams.*)
set(fluid_named "")
foreach(part ${fluid_parts} poisson_navier_stokes)
  string(REPLACE ":" ";" spec ${part})
  list(POP_FRONT spec suffix)
  if(spec)
    list(JOIN spec ":" filter)
    list(APPEND fluid_named ${spec})
  else()
    list(JOIN fluid_named ":" filter)
    set(filter "-${filter}")
  endif()
  flagella_add_test(fluid_${suffix} EXE test_fluid LABELS unit ARGS --gtest_filter=${filter})
  flagella_add_test(fluid_${suffix}_np2 EXE test_fluid NP 2 LABELS unit ARGS --gtest_filter=${filter})
endforeach()

# test_coupling runs the whole driver (Simulation), so it is regression. RankCountDoesNotChange-
# Trajectory compares against a serial run and is meaningful on two ranks only; the RungeKutta
# comparison runs on one.
flagella_add_executable(test_coupling test_coupling.cpp LINK flagella_run)
flagella_add_test(coupling EXE test_coupling LABELS regression
  ARGS --gtest_filter=-Regression.*:Dynamics.RankCountDoesNotChangeTrajectory)
flagella_add_test(coupling_wave_direction EXE test_coupling LABELS regression ARGS --gtest_filter=Regression.*)
flagella_add_test(coupling_np2 EXE test_coupling NP 2 LABELS regression ARGS --gtest_filter=-Regression.*:*RungeKutta*)

flagella_add_executable(test_implicit test_implicit.cpp LINK flagella_run)
flagella_add_test(implicit_steps EXE test_implicit LABELS regression)

# Every scene starts: reads its options (all used), builds grid, fluid and rods, takes two steps.
file(GLOB scene_files RELATIVE ${PROJECT_SOURCE_DIR}/options ${PROJECT_SOURCE_DIR}/options/*.opts)
foreach(scene ${scene_files})
  string(REGEX REPLACE "\\.opts$" "" name ${scene})
  if(name STREQUAL "paper_table1" OR name STREQUAL "pair_geometry" OR name STREQUAL "pair_stepping"
     OR name STREQUAL "krylov_cycles" OR name STREQUAL "motor_ecoli" OR name STREQUAL "hook_ecoli")
    continue()
  endif()
  add_test(NAME scene_${name}
    COMMAND $<TARGET_FILE:flagella> -options_file options/${scene} -ts_max_steps 2
            -output_dir ${CMAKE_BINARY_DIR}/scenes/${name}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(scene_${name} PROPERTIES LABELS regression)
endforeach()

# krylov_cycles.opts is appended after a scene.
add_test(NAME scene_krylov_cycles
  COMMAND $<TARGET_FILE:flagella> -options_file options/quick_single_ccw.opts
          -options_file options/krylov_cycles.opts -ts_max_steps 2
          -output_dir ${CMAKE_BINARY_DIR}/scenes/krylov_cycles
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(scene_krylov_cycles PROPERTIES LABELS regression)

# motor_ecoli.opts and hook_ecoli.opts are appended after a scene.
add_test(NAME scene_motor_hook_ecoli
  COMMAND $<TARGET_FILE:flagella> -options_file options/quick_single_ccw.opts
          -options_file options/motor_ecoli.opts -options_file options/hook_ecoli.opts
          -ts_max_steps 2 -output_dir ${CMAKE_BINARY_DIR}/scenes/motor_hook_ecoli
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(scene_motor_hook_ecoli PROPERTIES LABELS regression)

# pair_stepping.opts is appended after a scene with contact.
add_test(NAME scene_pair_stepping
  COMMAND $<TARGET_FILE:flagella> -options_file options/quick_pair_ll_ccw_ccw.opts
          -options_file options/pair_stepping.opts -ts_max_steps 2
          -output_dir ${CMAKE_BINARY_DIR}/scenes/pair_stepping
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(scene_pair_stepping PROPERTIES LABELS regression)

flagella_add_executable(test_restart test_restart.cpp LINK flagella_run)
flagella_add_test(restart EXE test_restart LABELS regression)
flagella_add_test(restart_np2 EXE test_restart NP 2 LABELS regression)

# A short run of a pair, then postprocess/*.py on its output: each must write a non-empty PNG.
add_test(NAME postprocess_scripts
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/postprocess_test.sh $<TARGET_FILE:flagella>
          ${CMAKE_BINARY_DIR}/postprocess_test
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(postprocess_scripts PROPERTIES LABELS regression TIMEOUT 300)

add_test(NAME bad_input COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bad_input_test.sh
  $<TARGET_FILE:flagella> ${CMAKE_BINARY_DIR}/bad_input WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME blowup_stop COMMAND bash ${PROJECT_SOURCE_DIR}/tests/blowup_test.sh
  $<TARGET_FILE:flagella> ${CMAKE_BINARY_DIR}/blowup WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME restart_process COMMAND bash ${PROJECT_SOURCE_DIR}/tests/restart_process_test.sh
  $<TARGET_FILE:flagella> ${CMAKE_BINARY_DIR}/restart_process WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME explicit_modes COMMAND bash ${PROJECT_SOURCE_DIR}/tests/explicit_modes_test.sh
  $<TARGET_FILE:explicit_modes> ${CMAKE_BINARY_DIR}/explicit_modes WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(bad_input blowup_stop restart_process explicit_modes PROPERTIES LABELS regression)

# The run's files and how a run ends: a signal, -checkpoint_keep, the final state, the summary,
# a reused output directory, a restart into a new one, zero velocity at t = 0, a full disk.
add_test(NAME signal_stop COMMAND bash ${PROJECT_SOURCE_DIR}/tests/signal_test.sh
  $<TARGET_FILE:flagella> ${CMAKE_BINARY_DIR}/signal_stop WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(signal_stop PROPERTIES LABELS regression TIMEOUT 180)
foreach(case checkpoint_keep final_output summary reuse fresh_restart zero_velocity)
  add_test(NAME run_files_${case} COMMAND bash ${PROJECT_SOURCE_DIR}/tests/run_files_test.sh
    $<TARGET_FILE:flagella> ${CMAKE_BINARY_DIR}/run_files ${case}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(run_files_${case} PROPERTIES LABELS regression)
endforeach()
add_test(NAME full_disk COMMAND bash ${PROJECT_SOURCE_DIR}/tests/full_disk_test.sh
  $<TARGET_FILE:flagella> ${CMAKE_BINARY_DIR}/full_disk WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(full_disk PROPERTIES LABELS regression SKIP_RETURN_CODE 77)

flagella_add_executable(test_fluid_output test_fluid_output.cpp LINK flagella_io flagella_fluid VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOParallelXML)
flagella_add_test(fluid_output EXE test_fluid_output LABELS unit)
flagella_add_test(fluid_output_np2 EXE test_fluid_output NP 2 LABELS unit)

# The criterion that decides every outcome of REPRODUCTION.md, on synthetic pairs.csv rows.
add_test(NAME bundling_criterion COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/test_bundling.py
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(bundling_criterion PROPERTIES LABELS unit)

# The contact statistics of postprocess/contact_pairs.py on synthetic frames.
add_test(NAME contact_pairs COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/test_contact_pairs.py
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(contact_pairs PROPERTIES LABELS unit)

# The load-dependent motor laws and the hook (tests/test_motor_laws.py says what each checks).
add_test(NAME motor_laws COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/test_motor_laws.py
  $<TARGET_FILE:flagella>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(motor_laws PROPERTIES LABELS regression)

# Every gtest of every test executable is selected by some registration's --gtest_filter.
add_test(NAME gtest_coverage COMMAND bash ${PROJECT_SOURCE_DIR}/tests/gtest_coverage_test.sh
  ${CMAKE_CTEST_COMMAND} ${CMAKE_BINARY_DIR})
set_tests_properties(gtest_coverage PROPERTIES LABELS unit
  ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
