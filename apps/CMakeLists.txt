add_executable(fe2dem-dem-example dem_example.cc)
target_link_libraries(fe2dem-dem-example PRIVATE fe2dem_micro)

add_executable(fe2dem-rve rve_main.cc)
target_link_libraries(fe2dem-rve PRIVATE fe2dem_micro_prm fe2dem_coupling_checkpoint)
set_source_files_properties(rve_main.cc PROPERTIES COMPILE_OPTIONS "-Wno-pedantic")

add_executable(fe2dem fe2dem_main.cc)
target_link_libraries(fe2dem PRIVATE fe2dem_macro)
set_source_files_properties(fe2dem_main.cc PROPERTIES COMPILE_OPTIONS "-Wno-pedantic")
