add_executable(bench_growth bench_growth.cpp)
target_link_libraries(bench_growth PRIVATE stockline::growth benchmark::benchmark stockline::warnings)
target_compile_definitions(bench_growth PRIVATE STOCKLINE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
