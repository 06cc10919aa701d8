# Benchmarks print figures; they assert nothing. See bench/README.md.
foreach(b bench_format bench_solve bench_encode)
  add_executable(${b} ${b}.c)
  target_link_libraries(${b} PRIVATE mecanum_api)
endforeach()
