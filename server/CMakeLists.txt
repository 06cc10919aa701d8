# HTTP, threads and files; calls api/, never the physics directly.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)

set(OPENAPI_SRC ${CMAKE_SOURCE_DIR}/api/openapi.json)
set(OPENAPI_C ${CMAKE_CURRENT_BINARY_DIR}/openapi_doc.c)
add_custom_command(OUTPUT ${OPENAPI_C}
  COMMAND ${CMAKE_COMMAND} -DIN=${OPENAPI_SRC} -DOUT=${OPENAPI_C} -DNAME=openapi_json
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${OPENAPI_SRC} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding openapi.json")

add_library(mecanum_pool STATIC pool.c)
target_include_directories(mecanum_pool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mecanum_pool PUBLIC Threads::Threads)

add_library(mecanum_http STATIC http_server.c sweep_jobs.c config.c metrics.c static_files.c probe.c ${OPENAPI_C})
target_include_directories(mecanum_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mecanum_http PUBLIC mecanum_api mecanum_pool PkgConfig::MHD)

add_executable(mecanum-server main.c)
target_link_libraries(mecanum-server PRIVATE mecanum_http)
