# DEM benchmarks: the cost of each effect (Google Benchmark) and the heap scene used against LIGGGHTS.
add_executable(bench_dem_effects bench_dem_effects.cpp)
target_link_libraries(bench_dem_effects PRIVATE stockline::dem benchmark::benchmark stockline::warnings)
add_executable(bench_dem_heap bench_dem_heap.cpp)
target_link_libraries(bench_dem_heap PRIVATE stockline::dem stockline::warnings)
