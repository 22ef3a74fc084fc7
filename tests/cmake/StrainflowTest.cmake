# SPDX-License-Identifier: Apache-2.0
# strainflow_test(NAME SOURCES src... LABELS l...): a GoogleTest program and
# its CTest test, for tests/ and for the tests in a plugin's own folder
# (plugins/NAME/tests). Every test may load the test plugins (tests/plugins)
# and find the source tree and the CLI.
set(STRAINFLOW_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/plugins)
set(STRAINFLOW_TEST_PLUGINS tgood twrongabi tthrows tnosym tcounter tslow tstruct tlegacy)

function(strainflow_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE strainflow_model strainflow_estimation GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    STRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STRAINFLOW_TEST_PLUGIN_DIR="${STRAINFLOW_TEST_PLUGIN_DIR}"
    STRAINFLOW_CLI="$<TARGET_FILE:strainflow>")
  foreach(p IN LISTS STRAINFLOW_TEST_PLUGINS)
    add_dependencies(${name} sf_${p})
  endforeach()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT 300)
endfunction()
