# macro/: the deal.II quasistatic solver. Materials are seen only through coupling/material.h.
add_library(fe2dem_macro src/parameters.cc src/quasistatic_solver_2d.cc src/quasistatic_solver_3d.cc)
target_include_directories(fe2dem_macro PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fe2dem_macro PUBLIC fe2dem_coupling_prm fe2dem_dealii)
# deal.II headers trip -Wpedantic (extra ';') and unused-variable warnings of their own.
set_source_files_properties(src/quasistatic_solver_2d.cc src/quasistatic_solver_3d.cc src/parameters.cc
  PROPERTIES COMPILE_OPTIONS "-Wno-pedantic")
target_link_libraries(fe2dem_macro PUBLIC fe2dem_coupling_checkpoint)
