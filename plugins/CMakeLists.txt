# SPDX-License-Identifier: Apache-2.0
# condition reads calibration files with the model's one reader.
strainflow_add_plugin(condition SOURCES condition/condition.cpp LIBS strainflow_model)
strainflow_add_plugin(lagrange SOURCES lagrange/lagrange.cpp LIBS strainflow_estimation)
strainflow_add_plugin(ko SOURCES ko/ko.cpp LIBS strainflow_estimation)
strainflow_add_plugin(poly SOURCES poly/poly.cpp LIBS strainflow_estimation)
strainflow_add_plugin(modal SOURCES modal/modal.cpp LIBS strainflow_estimation)
strainflow_add_plugin(chain SOURCES chain/chain.cpp LIBS strainflow_estimation)
# Eigen's own SSE packets inside a Vector3d keep GCC from vectorizing the
# chain's loop across scans; without them the loop vectorizes (the same
# IEEE operations: no FMA either way, so the same bits).
target_compile_definitions(sf_chain PRIVATE EIGEN_DONT_VECTORIZE)
# Its kernel is built three times (strainflow/simd.hpp), which takes the
# file past GCC's limit on growth by inlining (40%): Eigen's 3-vector
# assignments were then left as calls, and a loop with calls in it stays
# scalar (no ymm or zmm in the AVX2 and AVX-512 copies).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(sf_chain PRIVATE --param=inline-unit-growth=100)
endif()
strainflow_add_plugin(global SOURCES global/global.cpp LIBS strainflow_estimation)
strainflow_add_plugin(csv SOURCES csv/csv.cpp)
strainflow_add_plugin(null SOURCES null/null.cpp)
strainflow_add_plugin(record SOURCES record/record.cpp LIBS strainflow::recording)
strainflow_add_plugin(mcap SOURCES mcap/mcap_sink.cpp LIBS strainflow_ros2_msgs)

add_subdirectory(dds)
add_subdirectory(ros2)
add_subdirectory(view)
add_subdirectory(template_sink)  # the sink to copy

# Each plugin's own tests, in its folder: unit tests in the plugin harness.
if(STRAINFLOW_BUILD_TESTS)
  add_subdirectory(condition/tests)
endif()
