# base/: errors, input checks and atomic files, below micro/, coupling/ and macro/ (no Eigen, MPI or deal.II).
add_library(fe2dem_base src/errors.cc src/files.cc)
target_include_directories(fe2dem_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fe2dem_base PUBLIC fe2dem_flags)
