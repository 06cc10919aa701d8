# Benchmarks print figures; they assert nothing. See bench/README.md.
foreach(b bench_format bench_solve bench_encode)
  add_executable(${b} ${b}.c)
  target_link_libraries(${b} PRIVATE mecanum_api)
endforeach()
# The yardstick (floor.c) and SciPy's script are bench_solve's only.
target_sources(bench_solve PRIVATE floor.c)
target_compile_definitions(bench_solve PRIVATE BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# gzip of the API's replies (server/base/compress.c, compiled in: it needs only zlib).
find_package(ZLIB REQUIRED)
add_executable(bench_gzip bench_gzip.c ${CMAKE_SOURCE_DIR}/server/base/compress.c)
target_include_directories(bench_gzip PRIVATE ${CMAKE_SOURCE_DIR}/server ${CMAKE_SOURCE_DIR})
target_link_libraries(bench_gzip PRIVATE mecanum_api ZLIB::ZLIB)
