# fit benchmarks: one Eq. 9 fit through Ceres (+ covariance) against a plain Eigen QR solve (baseline), and
# the whole in-memory refit of 16 cases (per-case fits, surfaces, joint fit).
add_executable(bench_fit bench_fit.cpp)
target_link_libraries(bench_fit PRIVATE stockline::fit benchmark::benchmark stockline::warnings)
