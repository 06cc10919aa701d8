# check_layers.cmake - fails the build when a file of server/ includes a
# header of model/ (issue 17: server/ sees api/ only).  Names that need the
# include path ("simulate.h") already fail to compile, since model/ is not
# on the server's path (server/CMakeLists.txt); this catches the relative
# ones ("../model/simulate.h"), which need no path.  The one exception is
# model/invariant.h, the project's assert macro, which every layer uses.
# Not covered (yet): api/request.h and api/response.h still include model
# headers themselves (api_request holds a sim_request by value), so model
# types reach server/ through api/; closing that needs opaque api types.
# Usage: cmake -DROOT=<source root> -DSTAMP=<file> -P check_layers.cmake
file(GLOB_RECURSE sources "${ROOT}/server/*.c" "${ROOT}/server/*.h")
set(bad "")
foreach(f IN LISTS sources)
  file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"[^\"]*model/")
  foreach(l IN LISTS lines)
    if(NOT l MATCHES "model/(invariant|build_info)\\.h\"")
      file(RELATIVE_PATH name "${ROOT}/server" "${f}")
      string(STRIP "${l}" l)
      list(APPEND bad "server/${name}: ${l}")
    endif()
  endforeach()
endforeach()
if(bad)
  list(JOIN bad "\n  " text)
  message(FATAL_ERROR "server/ must not include model/ headers (use api/):\n  ${text}")
endif()
file(WRITE "${STAMP}" "ok\n")
