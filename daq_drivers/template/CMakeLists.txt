# SPDX-License-Identifier: Apache-2.0
# Builds in the strainflow tree, or on its own against an installed
# strainflow:
#   cmake -S daq_drivers/template -B build-driver -DCMAKE_PREFIX_PATH=/usr/local
#   cmake --build build-driver && ctest --test-dir build-driver
cmake_minimum_required(VERSION 3.22)
if(NOT TARGET strainflow::sdk)
  project(strainflow_template_driver CXX)
  set(CMAKE_CXX_STANDARD 20)
  find_package(strainflow REQUIRED)
  enable_testing()
endif()

strainflow_add_plugin(template SOURCES template_driver.cpp)
# The conformance suite: start/stop/restart, bad parameters refused,
# sequence numbers and timestamps monotonic, prompt stop.
strainflow_add_conformance_test(template_conformance sf_template)
# A unit test of the driver alone, in the plugin harness (strainflow::model).
add_executable(test_template test_template.cpp)
target_link_libraries(test_template PRIVATE strainflow::model)
add_dependencies(test_template sf_template)
add_test(NAME template_harness COMMAND test_template ${STRAINFLOW_DEFAULT_ROBOT} $<TARGET_FILE_DIR:sf_template>)
# Both again on another arm (the example planar arm: two joints, two links
# of 18 strains): the driver fills whatever layout the robot has.
set(_planar ${STRAINFLOW_EXAMPLE_ROBOTS}/planar_two_link.yaml)
add_test(NAME template_harness_planar COMMAND test_template ${_planar} $<TARGET_FILE_DIR:sf_template>)
add_test(NAME template_conformance_planar COMMAND ${STRAINFLOW_CONFORMANCE} $<TARGET_FILE:sf_template> --robot ${_planar})
set_tests_properties(template_conformance_planar PROPERTIES LABELS "conformance" TIMEOUT 120)
