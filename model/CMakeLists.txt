# Physics and SUNDIALS only: no JSON, no HTTP.
add_library(mecanum_model STATIC
  robot.c torque.c dynamics.c linsolve.c lagrange1.c integrator.c simulate.c divergence.c)
target_include_directories(mecanum_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mecanum_model PUBLIC
  SUNDIALS::cvode_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared
  SUNDIALS::sunnonlinsolfixedpoint_shared ${MATH_LIBRARY})
