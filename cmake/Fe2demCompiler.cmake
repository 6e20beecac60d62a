# Compiler set-up shared by every target: warnings on, ccache where installed, native tuning optional.
find_program(FE2DEM_CCACHE ccache)
if(FE2DEM_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${FE2DEM_CCACHE})
  message(STATUS "fe2dem: using ccache (${FE2DEM_CCACHE})")
endif()

option(FE2DEM_NATIVE "Tune for the build machine (-march=native)" ON)

add_library(fe2dem_flags INTERFACE)
# -Wno-maybe-uninitialized: GCC 12 false positives inside Eigen's AVX-512 intrinsics with -march=native
# -ffp-contract=fast: fused multiply-adds (ISO C++ mode turns them off); results stay deterministic
# for a given binary
target_compile_options(fe2dem_flags INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter -Wno-maybe-uninitialized
                       -ffp-contract=fast $<$<CONFIG:Release>:-O3>)
if(FE2DEM_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native FE2DEM_HAS_MARCH_NATIVE)
  if(FE2DEM_HAS_MARCH_NATIVE)
    target_compile_options(fe2dem_flags INTERFACE -march=native)
  endif()
endif()
