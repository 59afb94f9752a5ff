find_package(benchmark REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only Boost.Interval, the peer of interval_bench

add_executable(interval_bench interval_bench.cpp)
target_link_libraries(interval_bench PRIVATE cedar benchmark::benchmark Boost::headers cedar_warnings cedar_fp)
