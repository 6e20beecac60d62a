add_executable(fe2dem-dem-example dem_example.cc)
target_link_libraries(fe2dem-dem-example PRIVATE fe2dem_micro)
