# coupling/: the material-point interface, analytic materials, the MPI pool of DEM RVEs.
add_library(fe2dem_coupling src/analytic_materials.cc src/dem_rve_material.cc)
target_include_directories(fe2dem_coupling PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fe2dem_coupling PUBLIC fe2dem_micro MPI::MPI_CXX)

# The prm section "Material" (deal.II ParameterHandler only, no FE header).
add_library(fe2dem_coupling_prm src/material_parameters.cc)
target_link_libraries(fe2dem_coupling_prm PUBLIC fe2dem_coupling fe2dem_micro_prm fe2dem_dealii)

# Two-scale checkpoints in one parallel HDF5 file (MPI-IO), and one point read serially (fe2dem-rve);
# no deal.II header.
add_library(fe2dem_coupling_checkpoint src/checkpoint.cc)
target_include_directories(fe2dem_coupling_checkpoint SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(fe2dem_coupling_checkpoint PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(fe2dem_coupling_checkpoint PUBLIC fe2dem_coupling MPI::MPI_CXX PRIVATE ${HDF5_LIBRARIES})
