# check_layers.cmake - fails the build when a C file includes a header of a
# layer above its own, includes a header that is not in the project where
# a project header is meant, or when the includes between modules (a .c, its
# .h and its private X_internal.h are one module) form a cycle.  Each failure names the file and the
# include.  The rules are server/README.md's "Layers"; tests/test_layers.cmake
# shows that an upward include and a cycle do fail.
#
# Layers, lowest first.  A file may include its own folder's headers and
# those of the layers below it, except that server/ sees model/ only
# through api/ (MODEL_FOR_SERVER lists the model headers it may use),
# and cli/ is a client of api/ as the server is.
#
# Quoted includes are resolved as the compiler does with our include paths:
# the including file's folder, then server/, then the source root.  Angle
# includes (<microhttpd.h>) are system headers and not checked here; which
# layers link libmicrohttpd, hiredis or SUNDIALS is server/CMakeLists.txt's.
#
# Usage: cmake -DROOT=<source root> [-DSTAMP=<file>] -P check_layers.cmake
cmake_minimum_required(VERSION 3.18)
set(LAYERS model api cli server/base server/sched server/jobs/redis/client server/jobs
    server/jobs/redis server/http server/endpoints server/main)
set(MODEL_FOR_SERVER model/invariant.h model/build_info.h model/bulk.h)

# The layer of a path relative to ROOT: its folder, if that is a layer; else "".
function(layer_of path out)
  get_filename_component(dir "${path}" DIRECTORY)
  if(dir IN_LIST LAYERS)
    set(${out} "${dir}" PARENT_SCOPE)
  else()
    set(${out} "" PARENT_SCOPE)
  endif()
endfunction()

function(layer_index layer out)
  list(FIND LAYERS "${layer}" i)
  set(${out} ${i} PARENT_SCOPE)
endfunction()

# May a file of layer `from` include `target` (a path relative to ROOT)?
function(may_include from target out)
  layer_of("${target}" to)
  set(ok 0)
  if(to STREQUAL from)
    set(ok 1)
  elseif(NOT to STREQUAL "")
    layer_index("${from}" i_from)
    layer_index("${to}" i_to)
    if(i_to LESS i_from)
      set(ok 1)
      if(from MATCHES "^(server|cli)" AND to STREQUAL "model" AND NOT target IN_LIST MODEL_FOR_SERVER)
        set(ok 0)
      endif()
      if(from STREQUAL "cli" AND to MATCHES "^server")
        set(ok 0)
      endif()
    endif()
  endif()
  set(${out} ${ok} PARENT_SCOPE)
endfunction()

file(GLOB_RECURSE sources RELATIVE "${ROOT}" "${ROOT}/model/*.[ch]" "${ROOT}/api/*.[ch]"
     "${ROOT}/cli/*.[ch]" "${ROOT}/server/*.[ch]")
list(SORT sources)
set(errors "")
set(modules "")
foreach(f IN LISTS sources)
  layer_of("${f}" from)
  if(from STREQUAL "")
    list(APPEND errors "${f}: in no layer (add its folder to LAYERS in server/check_layers.cmake)")
    continue()
  endif()
  string(REGEX REPLACE "(_internal)?\\.[ch]$" "" mod "${f}")
  list(APPEND modules "${mod}")
  get_filename_component(dir "${f}" DIRECTORY)
  file(STRINGS "${ROOT}/${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
  foreach(l IN LISTS lines)
    string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]*)\".*" "\\1" inc "${l}")
    set(target "")
    foreach(base IN ITEMS "${dir}" "server" ".")
      if(target STREQUAL "" AND EXISTS "${ROOT}/${base}/${inc}")
        get_filename_component(abs "${ROOT}/${base}/${inc}" ABSOLUTE)
        file(RELATIVE_PATH target "${ROOT}" "${abs}")
      endif()
    endforeach()
    if(target STREQUAL "")
      # openapi_doc.c and the tests' headers are not included from here;
      # anything else unresolved is a typo or a header outside the layers.
      list(APPEND errors "${f}: #include \"${inc}\" is no file of the project")
      continue()
    endif()
    may_include("${from}" "${target}" ok)
    if(NOT ok)
      layer_of("${target}" to)
      list(APPEND errors "${f}: #include \"${inc}\": ${from}/ may not include ${target} (${to}/ is not below it)")
    endif()
    string(REGEX REPLACE "(_internal)?\\.[ch]$" "" tmod "${target}")
    if(NOT tmod STREQUAL mod)
      set_property(GLOBAL APPEND PROPERTY "edges:${mod}" "${tmod}")
    endif()
  endforeach()
endforeach()
list(REMOVE_DUPLICATES modules)

# Cycles: depth-first search; state 1 = on the current path, 2 = done.
function(visit m path)
  get_property(state GLOBAL PROPERTY "state:${m}")
  if(state STREQUAL "2")
    return()
  endif()
  if(state STREQUAL "1")
    list(FIND path "${m}" i)
    list(SUBLIST path ${i} -1 loop)
    list(APPEND loop "${m}")
    list(JOIN loop " -> " text)
    set_property(GLOBAL APPEND PROPERTY cycles "include cycle: ${text}")
    return()
  endif()
  set_property(GLOBAL PROPERTY "state:${m}" 1)
  list(APPEND path "${m}")
  get_property(next GLOBAL PROPERTY "edges:${m}")
  list(REMOVE_DUPLICATES next)
  foreach(n IN LISTS next)
    visit("${n}" "${path}")
  endforeach()
  set_property(GLOBAL PROPERTY "state:${m}" 2)
endfunction()
foreach(m IN LISTS modules)
  visit("${m}" "")
endforeach()
get_property(cycles GLOBAL PROPERTY cycles)
list(APPEND errors ${cycles})

if(errors)
  list(JOIN errors "\n  " text)
  message(FATAL_ERROR "Layer check failed (server/README.md, \"Layers\"):\n  ${text}")
endif()
list(LENGTH modules n)
message(STATUS "layers: ${n} modules, no upward include, no include cycle")
if(STAMP)
  file(WRITE "${STAMP}" "ok\n")
endif()
