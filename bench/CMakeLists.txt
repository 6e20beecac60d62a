add_executable(fe2dem-bench-dem dem_bench.cc)
target_link_libraries(fe2dem-bench-dem PRIVATE fe2dem_micro)
