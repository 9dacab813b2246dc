# Google Benchmark micro-benchmarks of the QP solver and the safety filters.
# The top-level CMakeLists.txt finds the benchmark package when
# SAFEQP_BUILD_BENCH is ON. See bench/README.md for how to run them.
add_executable(safeqp_bench bench_filters.cc)
target_link_libraries(safeqp_bench PRIVATE safeqp_core benchmark::benchmark)
