cmake_minimum_required(VERSION 3.18)
project(mecanum_sim VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# address: ASan+UBSan; thread: TSan.  Empty: none.
set(MECANUM_SANITIZE "" CACHE STRING "Sanitizers: '', 'address' or 'thread'")
option(MECANUM_WERROR "Treat warnings as errors" ON)
option(MECANUM_BENCH "Build the benchmarks in bench/" ON)
option(MECANUM_FUZZ "Build the libFuzzer targets (clang; use with MECANUM_SANITIZE=address)" OFF)

add_compile_definitions(_DEFAULT_SOURCE)
add_compile_options(-Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes
                    -Wpointer-arith -Wcast-align -Wwrite-strings -Wformat=2
                    -Wundef -Wvla -fno-common)
if(MECANUM_WERROR)
  add_compile_options(-Werror)
endif()
if(MECANUM_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
elseif(MECANUM_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT MECANUM_SANITIZE STREQUAL "")
  message(FATAL_ERROR "MECANUM_SANITIZE must be '', 'address' or 'thread'")
endif()

if(MECANUM_FUZZ)
  # coverage feedback for all our code, not just the fuzz entry points
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(SUNDIALS 6 REQUIRED CONFIG)
find_package(cJSON REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_library(MATH_LIBRARY m REQUIRED)

# cJSON's config package names a target in some versions and only variables
# in others (Debian 12: variables).
if(TARGET cjson)
  set(CJSON_LIB cjson)
else()
  set(CJSON_LIB ${CJSON_LIBRARIES})
endif()

add_subdirectory(model)
add_subdirectory(api)
add_subdirectory(cli)
add_subdirectory(server)
if(MECANUM_BENCH)
  add_subdirectory(bench)
endif()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(MECANUM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
