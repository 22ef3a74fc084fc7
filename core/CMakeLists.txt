# SPDX-License-Identifier: Apache-2.0
configure_file(include/strainflow/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/strainflow/version.h @ONLY)

# The engine's half of the plugin SDK: the ABI, blocks, parameters, the
# plugin macros (headers only). The domain floor (model/) adds the robot's
# half and makes the two strainflow::sdk, what a plugin compiles against.
add_library(strainflow_engine_sdk INTERFACE)
add_library(strainflow::engine_sdk ALIAS strainflow_engine_sdk)
set_target_properties(strainflow_engine_sdk PROPERTIES EXPORT_NAME engine_sdk)
target_compile_features(strainflow_engine_sdk INTERFACE cxx_std_20)
# No contraction of a * b + c into FMA: the block kernels (strainflow/
# simd.hpp) are built for the baseline, AVX2 and AVX-512F, and AVX-512F has
# FMA, which would give that copy other bits than the rest. For every
# plugin, in this tree or out of it.
target_compile_options(strainflow_engine_sdk INTERFACE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-ffp-contract=off>)
target_include_directories(strainflow_engine_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

# The engine: values and graphs (parse, resolve, instantiate), the plugin
# loader, the engine and its statistics. It knows no robot: a graph's robot
# file is read by a RobotSource it is given (src/robot_source.hpp). Its own
# headers (src/) serve this tree; the plugin harness (model/) builds on it,
# so it is installed and exported as strainflow::core.
add_library(strainflow_core STATIC
  src/value.cpp
  src/files.cpp
  src/yaml_value.cpp
  src/reload.cpp
  src/plugin_file.cpp
  src/loader.cpp
  src/descriptor_check.cpp
  src/param_check.cpp
  src/graph_parse.cpp
  src/graph_resolve.cpp
  src/graph_schedule.cpp
  src/graph_instantiate.cpp
  src/balancer.cpp
  src/engine.cpp
  src/engine_report.cpp
  src/stats.cpp
  src/host.cpp
  src/machine.cpp)
add_library(strainflow::core ALIAS strainflow_core)
set_target_properties(strainflow_core PROPERTIES EXPORT_NAME core)
# Its headers are included path-qualified from the tree's root ("core/src/engine.hpp").
target_include_directories(strainflow_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(strainflow_core PUBLIC strainflow::engine_sdk Threads::Threads ${CMAKE_DL_LIBS}
                                      PRIVATE yaml-cpp Boost::headers OpenSSL::Crypto)
target_compile_definitions(strainflow_core PRIVATE
  STRAINFLOW_BUILD_PLUGIN_DIR="${STRAINFLOW_BUILD_PLUGIN_DIR}"
  STRAINFLOW_INSTALL_PLUGIN_DIR="${STRAINFLOW_INSTALL_PLUGIN_DIR}")

install(DIRECTORY include/strainflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/strainflow/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/strainflow)
install(TARGETS strainflow_engine_sdk strainflow_core EXPORT strainflowTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
