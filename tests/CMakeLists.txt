function(mecanum_c_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE mecanum_api)
  add_test(NAME ${name} COMMAND ${name})
endfunction()

mecanum_c_test(test_lagrange1)
mecanum_c_test(test_closed_forms)
mecanum_c_test(test_invariants)
mecanum_c_test(test_torques)
mecanum_c_test(test_dtoa)
mecanum_c_test(test_sweep)
add_executable(test_pool test_pool.c)
target_link_libraries(test_pool PRIVATE mecanum_pool)
target_include_directories(test_pool PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME test_pool COMMAND test_pool)
add_test(NAME test_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh
         $<TARGET_FILE:mecanum-sim> ${CMAKE_CURRENT_SOURCE_DIR}/validation_cases.tsv)

find_package(CURL REQUIRED)
add_executable(test_server test_server.c http_client.c)
target_link_libraries(test_server PRIVATE mecanum_api CURL::libcurl Threads::Threads)
add_test(NAME test_server COMMAND test_server $<TARGET_FILE:mecanum-server>)
set_tests_properties(test_server PROPERTIES TIMEOUT 300)

# The explorer page in Debian's chromium; screenshots land in build/artifacts/.
add_test(NAME test_browser COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/run.sh
         $<TARGET_FILE:mecanum-server> ${CMAKE_SOURCE_DIR}/static ${CMAKE_BINARY_DIR}/artifacts)
set_tests_properties(test_browser PROPERTIES TIMEOUT 600)

add_executable(test_hardening test_hardening.c http_client.c)
target_link_libraries(test_hardening PRIVATE mecanum_api CURL::libcurl Threads::Threads m)
add_test(NAME test_hardening COMMAND test_hardening $<TARGET_FILE:mecanum-server>
         ${CMAKE_CURRENT_SOURCE_DIR}/validation_cases.tsv)
set_tests_properties(test_hardening PROPERTIES TIMEOUT 300)

add_executable(test_sweeps test_sweeps.c http_client.c)
target_link_libraries(test_sweeps PRIVATE mecanum_api CURL::libcurl Threads::Threads m)
add_test(NAME test_sweeps COMMAND test_sweeps $<TARGET_FILE:mecanum-server>)
set_tests_properties(test_sweeps PROPERTIES TIMEOUT 300)
