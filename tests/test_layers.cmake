# test_layers.cmake - the layer check (server/check_layers.cmake) passes on
# the tree and fails, naming the file and the include, on a copy of it
# changed in each way it must catch: an upward include, a model/ header
# included by server/, a header outside the include paths, an include
# cycle.  Usage: cmake -DROOT=<source root> -DWORK=<scratch dir> -P test_layers.cmake
set(tree "${WORK}/tree")
file(REMOVE_RECURSE "${tree}")
foreach(d model api cli server)
  file(COPY "${ROOT}/${d}" DESTINATION "${tree}" FILES_MATCHING PATTERN "*.[ch]" PATTERN "check_layers.cmake")
endforeach()

set(failures 0)
set(passes 0)
# run(label expect_ok [must_contain...])
function(run label expect_ok)
  execute_process(COMMAND ${CMAKE_COMMAND} -DROOT=${tree} -P ${tree}/server/check_layers.cmake
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  set(ok 1)
  if(expect_ok AND NOT rc EQUAL 0)
    set(ok 0)
  elseif(NOT expect_ok AND rc EQUAL 0)
    set(ok 0)
  endif()
  foreach(text IN LISTS ARGN)
    string(FIND "${out}" "${text}" at)
    if(at EQUAL -1)
      set(ok 0)
    endif()
  endforeach()
  if(ok)
    message(STATUS "ok: ${label}")
    math(EXPR n "${passes} + 1")
    set(passes ${n} PARENT_SCOPE)
  else()
    message(STATUS "FAILED: ${label} (exit ${rc}, wanted text: ${ARGN})\n${out}")
    math(EXPR n "${failures} + 1")
    set(failures ${n} PARENT_SCOPE)
  endif()
endfunction()

# mutate(file line): appends an include line to a copy's file; restore() undoes all.
function(mutate file line)
  file(APPEND "${tree}/${file}" "${line}\n")
endfunction()
function(restore file)
  file(COPY_FILE "${ROOT}/${file}" "${tree}/${file}")
endfunction()

run("the tree as it is" 1 "no upward include, no include cycle")

mutate(server/sched/pool.c "#include \"endpoints/routes.h\"")
run("sched/ including endpoints/" 0 "server/sched/pool.c" "endpoints/routes.h" "may not include")
restore(server/sched/pool.c)

mutate(server/jobs/sweep_jobs.h "#include \"http/metrics.h\"")
run("jobs/ including http/" 0 "server/jobs/sweep_jobs.h" "http/metrics.h")
restore(server/jobs/sweep_jobs.h)

mutate(server/endpoints/simulations.c "#include \"model/simulate.h\"")
run("server/ including a model/ header" 0 "server/endpoints/simulations.c" "model/simulate.h")
restore(server/endpoints/simulations.c)

mutate(server/http/metrics.c "#include \"simulate.h\"")
run("a header only another folder's include path finds" 0 "server/http/metrics.c" "is no file of the project")
restore(server/http/metrics.c)

mutate(api/outbuf.h "#include \"../cli/main.c\"")
run("api/ including cli/" 0 "api/outbuf.h" "may not include")
restore(api/outbuf.h)

mutate(model/robot.h "#include \"dynamics.h\"") # dynamics.h includes robot.h
run("a cycle within a layer" 0 "include cycle" "model/robot" "model/dynamics")
restore(model/robot.h)

run("the tree restored" 1 "no upward include, no include cycle")
message(STATUS "test_layers: ${passes} passed, ${failures} failed")
if(failures GREATER 0)
  message(FATAL_ERROR "test_layers failed")
endif()
