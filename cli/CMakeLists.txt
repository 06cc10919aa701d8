add_executable(mecanum-sim main.c)
target_link_libraries(mecanum-sim PRIVATE mecanum_api)
