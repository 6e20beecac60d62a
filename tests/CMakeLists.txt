include(GoogleTest)
add_executable(fe2dem-test-micro
  micro/test_periodic_cell.cc
  micro/test_contact_laws.cc
  micro/test_contact_law_contract.cc
  micro/test_dem_system.cc
  micro/test_packing_file.cc
  micro/test_state_file.cc
  micro/test_mixed_loading.cc
  micro/test_loading_program.cc
  micro/test_critical_state.cc
  micro/test_rve.cc
  micro/test_strain_path.cc
  micro/test_network_tangent.cc
  micro/test_round_trip.cc)
target_link_libraries(fe2dem-test-micro PRIVATE fe2dem_micro fe2dem_micro_state GTest::gtest GTest::gtest_main)
gtest_discover_tests(fe2dem-test-micro DISCOVERY_MODE PRE_TEST)

add_executable(fe2dem-test-coupling coupling/test_analytic_materials.cc coupling/test_fd_tangent.cc
  coupling/test_load_balance.cc coupling/test_point_state_codec.cc)
target_link_libraries(fe2dem-test-coupling PRIVATE fe2dem_coupling GTest::gtest GTest::gtest_main)
gtest_discover_tests(fe2dem-test-coupling DISCOVERY_MODE PRE_TEST)

# The pool of material points over MPI, at 1 rank through gtest and at 2 ranks.
add_executable(fe2dem-test-pool coupling/test_point_pool.cc)
target_link_libraries(fe2dem-test-pool PRIVATE fe2dem_coupling MPI::MPI_CXX GTest::gtest)
gtest_discover_tests(fe2dem-test-pool DISCOVERY_MODE PRE_TEST)
add_test(NAME pool.mpi2 COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS}
         $<TARGET_FILE:fe2dem-test-pool> ${MPIEXEC_POSTFLAGS})

# The macro solver on deal.II: at 1 rank through gtest, and the whole suite again at 2 ranks.
add_executable(fe2dem-test-macro macro/test_quasistatic.cc macro/test_finite_strain.cc macro/test_newton.cc
                                 macro/test_second_gradient.cc)
target_link_libraries(fe2dem-test-macro PRIVATE fe2dem_macro GTest::gtest)
target_compile_definitions(fe2dem-test-macro PRIVATE FE2DEM_PRM_DIR="${CMAKE_SOURCE_DIR}/prm")
set_source_files_properties(macro/test_quasistatic.cc macro/test_finite_strain.cc PROPERTIES COMPILE_OPTIONS "-Wno-pedantic")
gtest_discover_tests(fe2dem-test-macro DISCOVERY_MODE PRE_TEST)
add_test(NAME macro.mpi2 COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS}
         $<TARGET_FILE:fe2dem-test-macro> ${MPIEXEC_POSTFLAGS})

add_test(NAME fe2dem-rve.command-line
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_rve.sh $<TARGET_FILE:fe2dem-rve> ${CMAKE_SOURCE_DIR}/prm/rve)
add_test(NAME fe2dem-bench-dem.growth
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/bench_growth.sh $<TARGET_FILE:fe2dem-bench-dem>)
add_test(NAME fe2dem-bench-dem.versus-skin
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/bench_versus.sh $<TARGET_FILE:fe2dem-bench-dem>)
add_test(NAME fe2dem.command-line
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_macro.sh $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE} ${CMAKE_SOURCE_DIR}/prm)
add_test(NAME fe2.end-to-end
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_fe2.sh $<TARGET_FILE:fe2dem> $<TARGET_FILE:fe2dem-rve> ${MPIEXEC_EXECUTABLE})
add_test(NAME fe2.finite-strain
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_finite_strain.sh $<TARGET_FILE:fe2dem> $<TARGET_FILE:fe2dem-rve> ${MPIEXEC_EXECUTABLE})
add_test(NAME fe2.quiet-points
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_quiet_points.sh $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE})
add_test(NAME fe2.continued-trials
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_continued_trials.sh $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE})
add_test(NAME fe2.excited-probes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_excited_probes.sh $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE})
add_test(NAME macro.periodic
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_periodic.sh $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE})
add_test(NAME macro.softening-mesh-dependence
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_softening.sh $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE}
                 ${CMAKE_SOURCE_DIR}/prm ${CMAKE_SOURCE_DIR}/scripts)
add_test(NAME fe2.restart
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_restart.sh $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE} ${CMAKE_SOURCE_DIR}/prm)
add_test(NAME bench.fe2-front-quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2_front_quick.sh ${CMAKE_SOURCE_DIR} $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE}
                 $<TARGET_FILE:fe2dem-rve>)
# scripts/shear-band on synthetic band fields (Debian's python3 carries python3-vtk9)
add_test(NAME scripts.shear-band
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/shear_band.py ${CMAKE_SOURCE_DIR}/scripts
                 ${CMAKE_CURRENT_BINARY_DIR}/shear-band-output)

# One rank's error ends every rank (issue 28, 4): in the preparation, in a step and in a restart.
add_executable(fe2dem-test-damage-checkpoint tools/damage_checkpoint.cc)
target_include_directories(fe2dem-test-damage-checkpoint SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(fe2dem-test-damage-checkpoint PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(fe2dem-test-damage-checkpoint PRIVATE ${HDF5_LIBRARIES} MPI::MPI_CXX)
add_test(NAME fe2dem.rank-errors
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_rank_errors.sh $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE}
                 ${CMAKE_SOURCE_DIR}/prm $<TARGET_FILE:fe2dem-test-damage-checkpoint>)

# Extremes of the contact parameters and the scene (issue 29, 3): run or refused with the cause, never a NaN.
add_test(NAME fe2dem-rve.extremes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_rve_extremes.sh $<TARGET_FILE:fe2dem-rve> ${CMAKE_SOURCE_DIR}/prm/rve)

# Load steps 3, 10 and 30 times the examples' (issue 29, 2): recovered by cutbacks or exit 3, never a NaN.
add_test(NAME fe2dem.load-steps
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/fe2dem_load_steps.sh $<TARGET_FILE:fe2dem> ${MPIEXEC_EXECUTABLE}
                 ${CMAKE_SOURCE_DIR}/prm)

# Hostile input fuzzed (issue 28): 240 mutations of the prm examples and of a packing file, fixed seed.
add_test(NAME inputs.fuzz
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/fuzz_inputs.py $<TARGET_FILE:fe2dem>
                 $<TARGET_FILE:fe2dem-rve> ${CMAKE_SOURCE_DIR}/prm ${CMAKE_CURRENT_BINARY_DIR}/fuzz-inputs 240)
