# SPDX-License-Identifier: Apache-2.0
# Estimator math shared by the stage plugins, the tests and the benchmarks.
add_library(strainflow_estimation INTERFACE)
target_include_directories(strainflow_estimation INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/estimation/include)
target_link_libraries(strainflow_estimation INTERFACE strainflow::sdk Eigen3::Eigen)

strainflow_add_plugin(condition SOURCES condition/condition.cpp LIBS yaml-cpp)
strainflow_add_plugin(lagrange SOURCES lagrange/lagrange.cpp LIBS strainflow_estimation)
strainflow_add_plugin(ko SOURCES ko/ko.cpp LIBS strainflow_estimation)
strainflow_add_plugin(poly SOURCES poly/poly.cpp LIBS strainflow_estimation)
strainflow_add_plugin(modal SOURCES modal/modal.cpp LIBS strainflow_estimation)
strainflow_add_plugin(chain SOURCES chain/chain.cpp LIBS strainflow_estimation)
strainflow_add_plugin(global SOURCES global/global.cpp LIBS strainflow_estimation)
strainflow_add_plugin(csv SOURCES csv/csv.cpp)
strainflow_add_plugin(null SOURCES null/null.cpp)
strainflow_add_plugin(record SOURCES record/record.cpp LIBS strainflow::recording)
strainflow_add_plugin(mcap SOURCES mcap/mcap_sink.cpp LIBS strainflow::mcap)

add_subdirectory(dds)
add_subdirectory(ros2)
add_subdirectory(view)

# Each plugin's own tests, in its folder: unit tests in the plugin harness.
if(STRAINFLOW_BUILD_TESTS)
  add_subdirectory(estimation/tests)
  add_subdirectory(condition/tests)
endif()
