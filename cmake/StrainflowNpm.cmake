# SPDX-License-Identifier: Apache-2.0
# strainflow_npm_ci(NAME SOURCE_DIR DEST_DIR [TEST] [COPY from to ...])
# Runs `npm ci` against SOURCE_DIR's package.json and committed
# package-lock.json in DEST_DIR (in the build), again only when the lock
# changes; then copies files out of DEST_DIR/node_modules (COPY pairs,
# `from` relative to node_modules). Defines the target NAME and sets
# NAME_NODE_MODULES. Without npm, warns and defines nothing.
# TEST: packages only tests use. NAME is then not part of a plain build
# (scripts/demo.sh fetches none of them) but of the target
# strainflow_test_deps, which scripts/test.sh builds before running ctest.
find_program(STRAINFLOW_NPM npm)
find_program(STRAINFLOW_NODE node)
function(strainflow_npm_ci name src dest)
  cmake_parse_arguments(ARG "TEST" "" "COPY" ${ARGN})
  if(NOT STRAINFLOW_NPM OR NOT STRAINFLOW_NODE)
    message(WARNING "npm or node not found: ${name} is not installed, and the tests that need it are skipped")
    return()
  endif()
  set(stamp ${dest}/node_modules/.package-lock.json)
  set(outputs ${stamp})
  set(copies)
  list(LENGTH ARG_COPY n)
  if(n GREATER 0)
    math(EXPR last "${n} - 1")
    foreach(i RANGE 0 ${last} 2)
      math(EXPR j "${i} + 1")
      list(GET ARG_COPY ${i} from)
      list(GET ARG_COPY ${j} to)
      list(APPEND outputs ${to})
      get_filename_component(to_dir ${to} DIRECTORY)
      list(APPEND copies COMMAND ${CMAKE_COMMAND} -E make_directory ${to_dir})
      list(APPEND copies COMMAND ${CMAKE_COMMAND} -E copy_if_different ${dest}/node_modules/${from} ${to})
    endforeach()
  endif()
  add_custom_command(OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${dest}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src}/package.json ${src}/package-lock.json ${dest}/
    COMMAND ${STRAINFLOW_NPM} ci --no-audit --no-fund --loglevel=error --prefix ${dest}
    ${copies}
    DEPENDS ${src}/package.json ${src}/package-lock.json
    COMMENT "${name}: npm ci (${src}/package-lock.json)")
  if(ARG_TEST)
    add_custom_target(${name} DEPENDS ${outputs})
    add_dependencies(strainflow_test_deps ${name})
  else()
    add_custom_target(${name} ALL DEPENDS ${outputs})
  endif()
  set(${name}_NODE_MODULES ${dest}/node_modules PARENT_SCOPE)
endfunction()
