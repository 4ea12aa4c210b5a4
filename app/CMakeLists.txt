add_executable(flagella flagella.cpp)
target_link_libraries(flagella PRIVATE flagella_run)

# Timing of the Stokes solvers (not a test).
add_executable(bench_stokes bench_stokes.cpp)
target_link_libraries(bench_stokes PRIVATE flagella_run)

# Timing of whole IB steps of a scene, per stage (not a test).
add_executable(bench_ib_step bench_ib_step.cpp)
target_link_libraries(bench_ib_step PRIVATE flagella_run)

# The stiffest mode of the explicitly integrated right-hand side at a state (not a test).
add_executable(explicit_modes explicit_modes.cpp)
target_link_libraries(explicit_modes PRIVATE flagella_run)
