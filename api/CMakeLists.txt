# JSON/CSV codec over the model: no sockets, no threads.
add_library(mecanum_api STATIC dtoa.c outbuf.c api_error.c request.c response.c handler.c catalog.c sweep.c sweep_job.c)
target_include_directories(mecanum_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CJSON_INCLUDE_DIRS})
target_link_libraries(mecanum_api PUBLIC mecanum_model ${CJSON_LIB})
