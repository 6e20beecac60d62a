# micro/: the periodic DEM RVE engine. No FE, no MPI; deal.II base only in parameters.cc.
add_library(fe2dem_micro
  src/periodic_cell.cc
  src/neighbor_list.cc
  src/dem_system.cc
  src/packing.cc
  src/parameters.cc)
target_include_directories(fe2dem_micro PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fe2dem_micro PUBLIC Eigen3::Eigen fe2dem_flags PRIVATE fe2dem_dealii)
set_source_files_properties(src/parameters.cc PROPERTIES COMPILE_OPTIONS "-Wno-pedantic")
