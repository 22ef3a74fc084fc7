# SPDX-License-Identifier: Apache-2.0
# The sink to copy. Builds in the strainflow tree, or on its own against an
# installed strainflow:
#   cmake -S plugins/template_sink -B build-sink -DCMAKE_PREFIX_PATH=/usr/local
#   cmake --build build-sink && ctest --test-dir build-sink
cmake_minimum_required(VERSION 3.22)
if(NOT TARGET strainflow::sdk)
  project(strainflow_template_sink CXX)
  set(CMAKE_CXX_STANDARD 20)
  find_package(strainflow REQUIRED)
  enable_testing()
endif()

strainflow_add_plugin(template_sink SOURCES template_sink.cpp)
# A unit test of the sink alone, in the plugin harness (strainflow::model),
# on the paper's arm and on the example planar arm: the estimate's names
# are the same for both.
add_executable(test_template_sink test_template_sink.cpp)
target_link_libraries(test_template_sink PRIVATE strainflow::model)
add_dependencies(test_template_sink sf_template_sink)
add_test(NAME template_sink_harness COMMAND test_template_sink ${STRAINFLOW_DEFAULT_ROBOT}
                                            $<TARGET_FILE_DIR:sf_template_sink> ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME template_sink_harness_planar COMMAND test_template_sink ${STRAINFLOW_EXAMPLE_ROBOTS}/planar_two_link.yaml
                                                   $<TARGET_FILE_DIR:sf_template_sink> ${CMAKE_CURRENT_BINARY_DIR})
