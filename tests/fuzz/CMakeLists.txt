# libFuzzer targets (clang only); built when MECANUM_FUZZ=ON.
foreach(t fuzz_decode fuzz_handler)
  add_executable(${t} ${t}.c)
  target_link_libraries(${t} PRIVATE mecanum_api)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
