function(mecanum_c_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE mecanum_api)
  add_test(NAME ${name} COMMAND ${name})
endfunction()

mecanum_c_test(test_lagrange1)
mecanum_c_test(test_closed_forms)
mecanum_c_test(test_invariants)
mecanum_c_test(test_torques)
add_test(NAME test_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh
         $<TARGET_FILE:mecanum-sim> ${CMAKE_CURRENT_SOURCE_DIR}/validation_cases.tsv)
