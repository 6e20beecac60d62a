cmake_minimum_required(VERSION 3.18)
project(fe2dem VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(Fe2demCompiler)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(deal.II 9.4 REQUIRED HINTS /usr/share/cmake/deal.II)
find_package(MPI REQUIRED COMPONENTS CXX)
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(WARNING "fe2dem: the HDF5 found is not the MPI-parallel build (install libhdf5-openmpi-dev)")
endif()
find_package(GTest REQUIRED)
find_package(benchmark QUIET)

# deal.II as a plain imported library with its include directories, without its compile flags
# (micro/ keeps its own optimisation flags; only micro/src/parameters.cc sees a deal.II header).
add_library(fe2dem_dealii INTERFACE)
target_include_directories(fe2dem_dealii SYSTEM INTERFACE ${DEAL_II_INCLUDE_DIRS})
target_compile_definitions(fe2dem_dealii INTERFACE ${DEAL_II_USER_DEFINITIONS} ${DEAL_II_USER_DEFINITIONS_RELEASE})
target_link_libraries(fe2dem_dealii INTERFACE ${DEAL_II_LIBRARIES_RELEASE} MPI::MPI_CXX)

add_subdirectory(base)
add_subdirectory(micro)
add_subdirectory(coupling)
add_subdirectory(macro)
add_subdirectory(bench)
add_subdirectory(apps)

enable_testing()
add_subdirectory(tests)
