# micro/: the periodic DEM RVE engine. No FE, no MPI, no deal.II: a DEM-only study links none of them.
add_library(fe2dem_micro
  src/periodic_cell.cc
  src/neighbor_list.cc
  src/dem_system.cc
  src/packing.cc
  src/contact_laws.cc
  src/packing_file.cc
  src/mixed_loading.cc
  src/rve.cc
  src/strain_path.cc
  src/particle_output.cc
  src/network_tangent.cc
  src/time_step_limit.cc)
target_include_directories(fe2dem_micro PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fe2dem_micro PUBLIC fe2dem_base Eigen3::Eigen fe2dem_flags)
# the force pass takes square roots in SIMD lanes: no errno to set (GCC keeps sqrt scalar otherwise); the
# contact law runs in SIMD lanes over a chunk's contacts: no floating-point traps assumed, so that GCC may
# compute both sides of a select (it keeps branches otherwise). Neither changes a computed value.
target_compile_options(fe2dem_micro PRIVATE -fno-math-errno -fno-trapping-math)

# ParameterHandler declare/parse of the micro/ parameter aggregates (deal.II base only, no FE header).
add_library(fe2dem_micro_prm src/parameters.cc)
target_link_libraries(fe2dem_micro_prm PUBLIC fe2dem_micro fe2dem_dealii)

# HDF5 state files (the Open MPI build of HDF5, used serially here).
add_library(fe2dem_micro_state src/state_file.cc)
target_include_directories(fe2dem_micro_state SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(fe2dem_micro_state PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(fe2dem_micro_state PUBLIC fe2dem_micro PRIVATE ${HDF5_LIBRARIES} MPI::MPI_CXX)
