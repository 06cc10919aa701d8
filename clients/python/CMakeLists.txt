# The Python client's tests (docs/client.md): unittest against a real
# mecanum-server, once with numpy/pandas and once with them blocked, and the
# example notebook executed and checked.  Debian's python3 first: the apt
# packages scripts/setup.sh installs (python3-numpy, jupyter-nbconvert...)
# are for it, not for a python3 of pyenv or a venv earlier on PATH.
find_program(MECANUM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(MECANUM_PYTHON3 NAMES python3)
if(NOT MECANUM_PYTHON3)
  set(MECANUM_PYTHON3 python3) # the test then fails, saying so: scripts/setup.sh test installs it
endif()
set(_pyclient_env MECANUM_SERVER=$<TARGET_FILE:mecanum-server> ARTIFACT_DIR=${CMAKE_BINARY_DIR}/artifacts)
set(_pyclient_tests ${CMAKE_CURRENT_SOURCE_DIR}/tests)

# Skips (77) without numpy or pandas; MECANUM_REQUIRE_NOTEBOOK=1 (CI) fails instead.
add_test(NAME test_pyclient COMMAND ${MECANUM_PYTHON3} ${_pyclient_tests}/run_tests.py)
add_test(NAME test_pyclient_stdlib COMMAND ${MECANUM_PYTHON3} ${_pyclient_tests}/run_tests.py
         --without numpy,pandas,matplotlib)
# Skips (77) without nbconvert, ipykernel, numpy, pandas or matplotlib, as above.
add_test(NAME test_notebook COMMAND ${MECANUM_PYTHON3} ${_pyclient_tests}/check_notebook.py)
set_tests_properties(test_pyclient test_pyclient_stdlib test_notebook PROPERTIES
                     ENVIRONMENT "${_pyclient_env}" SKIP_RETURN_CODE 77 TIMEOUT 300)
