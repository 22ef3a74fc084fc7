# SPDX-License-Identifier: Apache-2.0
# Benchmarks: beside the tests, not among them (speed is measured, never
# asserted). Each prints medians and ratios against a baseline run in the
# same process.
set(STRAINFLOW_BENCH_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/plugins)
set(_i 1)
foreach(name bsource bpass)
  strainflow_add_plugin(${name} SOURCES bench_plugins.cpp DEFINITIONS BENCH_PLUGIN=${_i}
    OUTPUT_DIRECTORY ${STRAINFLOW_BENCH_PLUGIN_DIR} NO_INSTALL)
  math(EXPR _i "${_i} + 1")
endforeach()

add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE strainflow_model)
target_compile_definitions(bench_engine PRIVATE
  STRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}" STRAINFLOW_BENCH_PLUGIN_DIR="${STRAINFLOW_BENCH_PLUGIN_DIR}")
add_dependencies(bench_engine sf_bsource sf_bpass sf_sim sf_condition sf_lagrange sf_chain sf_global sf_null)

add_executable(bench_estimators bench_estimators.cpp)
target_link_libraries(bench_estimators PRIVATE strainflow_model strainflow_estimation benchmark::benchmark)
target_compile_definitions(bench_estimators PRIVATE STRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_estimators sf_sim sf_lagrange sf_chain sf_global sf_null)

# Not a benchmark of speed: the estimators' accuracy table of docs/estimators.md.
add_executable(accuracy_table accuracy_table.cpp)
target_link_libraries(accuracy_table PRIVATE strainflow_model strainflow_estimation)
target_compile_definitions(accuracy_table PRIVATE STRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_dds bench_dds.cpp)
target_compile_definitions(bench_dds PRIVATE STRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}" STRAINFLOW_CLI="$<TARGET_FILE:strainflow>")
add_dependencies(bench_dds strainflow sf_sim sf_dds sf_lagrange sf_chain sf_global)

add_executable(bench_condition bench_condition.cpp)
target_link_libraries(bench_condition PRIVATE strainflow_model benchmark::benchmark)
target_compile_definitions(bench_condition PRIVATE STRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_condition sf_sim sf_condition sf_null)

# The chain for any arm against the paper's hand-written one, and its
# scaling with the number of flexible links.
add_executable(bench_kinematics bench_kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE strainflow_estimation)
# As the chain plugin builds (plugins/CMakeLists.txt).
target_compile_definitions(bench_kinematics PRIVATE EIGEN_DONT_VECTORIZE)

# The NumPy batch peer is a correct peer: its EECP equals the product's on
# the same scans (numpy_peer.py --check-only; the timing is the benchmark's).
if(STRAINFLOW_BUILD_TESTS)
  find_program(STRAINFLOW_DEBIAN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  add_test(NAME numpy_peer_check
    COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/numpy_peer.py $<TARGET_FILE:strainflow> --check-only)
  set_tests_properties(numpy_peer_check PROPERTIES LABELS "integration" TIMEOUT 120)
endif()
