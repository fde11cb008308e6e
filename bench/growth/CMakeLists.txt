add_executable(bench_growth bench_growth.cpp)
target_link_libraries(bench_growth PRIVATE stockline::growth benchmark::benchmark stockline::warnings)
