# Physics and SUNDIALS only: no JSON, no HTTP.
add_library(mecanum_model STATIC
  bulk.c robot.c torque.c motor.c battery.c dynamics.c linsolve.c lagrange1.c erk_tables.c integrator.c sim_method.c simulate.c characterize.c
  divergence.c invariant.c finite.c nvector_small.c)
target_include_directories(mecanum_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mecanum_model PUBLIC ${MECANUM_SUNDIALS_LIBS} ${MATH_LIBRARY})

# Which SUNDIALS was linked, for /metrics: a library of its own whose include
# directory holds build_info.h alone, so server/ (which must not see model/)
# can link it directly.  The version comes from SUNDIALS' headers.
set(BUILD_INFO_INCLUDE ${CMAKE_CURRENT_BINARY_DIR}/build_info_include)
configure_file(build_info.h ${BUILD_INFO_INCLUDE}/build_info.h COPYONLY)
add_library(mecanum_build_info STATIC build_info.c)
target_include_directories(mecanum_build_info PUBLIC ${BUILD_INFO_INCLUDE})
target_link_libraries(mecanum_build_info PRIVATE ${MECANUM_SUNDIALS_LIBS})
target_compile_definitions(mecanum_build_info PRIVATE
  MECANUM_SUNDIALS_BUILD="${MECANUM_SUNDIALS_BUILD}" MECANUM_SUNDIALS_OPTIMISED="${MECANUM_SUNDIALS_OPTIMISED}")
