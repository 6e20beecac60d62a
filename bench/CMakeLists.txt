add_executable(fe2dem-bench-dem dem_bench.cc)
target_link_libraries(fe2dem-bench-dem PRIVATE fe2dem_micro)
# The study of issue 30 (doc/results/2026-12-18-stress-at-rest.md): the damped lattice's moduli.
add_executable(fe2dem-study-stress-at-rest stress_at_rest.cc)
target_link_libraries(fe2dem-study-stress-at-rest PRIVATE fe2dem_micro)
# Issue 25: the relaxed network tangent's cost against one FD probe.
add_executable(fe2dem-bench-network-tangent network_tangent_cost.cc)
target_link_libraries(fe2dem-bench-network-tangent PRIVATE fe2dem_micro)
# Issue 29: where the explicit integration goes unstable against the critical time step estimate.
add_executable(fe2dem-study-time-step time_step_stability.cc)
target_link_libraries(fe2dem-study-time-step PRIVATE fe2dem_micro)
# Issue 29: the FD tangent near the peak against the probe size.
add_executable(fe2dem-study-probe-size probe_size.cc)
target_link_libraries(fe2dem-study-probe-size PRIVATE fe2dem_micro)
