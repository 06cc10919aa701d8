# Benchmarks print figures; they assert nothing. See bench/README.md.
add_executable(bench_format bench_format.c)
target_link_libraries(bench_format PRIVATE mecanum_api)
