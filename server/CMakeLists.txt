# server/: HTTP, threads, jobs and files, one folder per layer (server/README.md).
# Each layer is a static library that links only the layers below it, and
# check_layers.cmake fails the build on an include that points upward.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)
# Sweep jobs shared by replicas (--redis): Debian's libhiredis-dev.
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)
find_package(ZLIB REQUIRED)

set(OPENAPI_SRC ${CMAKE_SOURCE_DIR}/api/openapi.json)
set(OPENAPI_C ${CMAKE_CURRENT_BINARY_DIR}/openapi_doc.c)
add_custom_command(OUTPUT ${OPENAPI_C}
  COMMAND ${CMAKE_COMMAND} -DIN=${OPENAPI_SRC} -DOUT=${OPENAPI_C} -DNAME=openapi_json
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${OPENAPI_SRC} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding openapi.json")

# Includes name a header by its path below server/ ("sched/pool.h") or below
# the source root ("api/handler.h"); check_layers.cmake says which are allowed.
set(MECANUM_SERVER_INCLUDES ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR} ${CJSON_INCLUDE_DIRS})

# The layer check runs before any server/ object is compiled.
set(LAYER_STAMP ${CMAKE_CURRENT_BINARY_DIR}/layers.ok)
file(GLOB_RECURSE LAYER_SOURCES ${CMAKE_SOURCE_DIR}/server/*.[ch] ${CMAKE_SOURCE_DIR}/api/*.[ch]
     ${CMAKE_SOURCE_DIR}/model/*.[ch] ${CMAKE_SOURCE_DIR}/cli/*.[ch])
add_custom_command(OUTPUT ${LAYER_STAMP}
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_SOURCE_DIR} -DSTAMP=${LAYER_STAMP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake
  DEPENDS ${LAYER_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake
  COMMENT "Checking the layers: no upward include, no include cycle")
add_custom_target(check_layers DEPENDS ${LAYER_STAMP})

# mecanum_layer(name sources... DEPS libs...): one layer's library.  The
# model and api libraries are linked for their symbols only ($<LINK_ONLY>),
# so their folders are not on a server/ file's include path.
function(mecanum_layer name)
  cmake_parse_arguments(L "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${L_SOURCES})
  target_include_directories(${name} PUBLIC ${MECANUM_SERVER_INCLUDES})
  target_link_libraries(${name} PUBLIC ${L_DEPS} Threads::Threads)
  # $<LINK_ONLY> drops api's usage requirements, its definitions included:
  # the one api/catalog.h needs is passed again here.
  target_compile_definitions(${name} PRIVATE MECANUM_PRESETS_DIR="${MECANUM_PRESETS_DIR}")
  add_dependencies(${name} check_layers)
endfunction()
add_library(mecanum_model_api_symbols INTERFACE) # $<LINK_ONLY> is honoured in INTERFACE links (CMake < 3.27)
target_link_libraries(mecanum_model_api_symbols INTERFACE $<LINK_ONLY:mecanum_api> $<LINK_ONLY:mecanum_model>)

mecanum_layer(mecanum_base SOURCES base/compress.c base/lock_order.c
              DEPS ZLIB::ZLIB)
mecanum_layer(mecanum_pool SOURCES sched/pool.c sched/fair_queue.c sched/budget.c sched/warm_cache.c
              DEPS mecanum_base mecanum_model_api_symbols)
mecanum_layer(mecanum_redis_client SOURCES jobs/redis/client/redis_url.c jobs/redis/client/redis_resolve.c
              jobs/redis/client/redis_conn.c
              DEPS mecanum_base PkgConfig::HIREDIS)
mecanum_layer(mecanum_jobs SOURCES jobs/sweep_jobs.c jobs/job_id.c
              DEPS mecanum_pool)
mecanum_layer(mecanum_redis_jobs SOURCES jobs/redis/redis_scripts.c jobs/redis/redis_jobs.c jobs/redis/redis_requests.c
              jobs/redis/redis_dispatch.c jobs/redis/redis_reader.c jobs/redis/redis_writer.c jobs/redis/redis_watcher.c
              DEPS mecanum_jobs mecanum_redis_client)
mecanum_layer(mecanum_http SOURCES http/client_addr.c http/conn_guard.c http/upload_share.c http/replies.c http/request_body.c
              http/strict_http.c http/response_gzip.c http/cached_doc.c http/static_files.c http/metrics.c http/config.c
              DEPS mecanum_redis_jobs PkgConfig::MHD mecanum_build_info)
mecanum_layer(mecanum_endpoints SOURCES endpoints/routes.c endpoints/simulations.c endpoints/sweep_endpoints.c
              endpoints/get_endpoints.c endpoints/doc_replies.c endpoints/queue_status.c endpoints/submit.c endpoints/live_session.c endpoints/process_metrics.c ${OPENAPI_C}
              DEPS mecanum_http)
mecanum_layer(mecanum_service SOURCES main/http_server.c main/probe.c
              DEPS mecanum_endpoints)

add_executable(mecanum-server main/main.c)
target_link_libraries(mecanum-server PRIVATE mecanum_service)
