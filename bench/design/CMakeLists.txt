add_executable(bench_design bench_design.cpp)
target_link_libraries(bench_design PRIVATE stockline::design benchmark::benchmark stockline::warnings)
target_compile_definitions(bench_design PRIVATE STOCKLINE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
