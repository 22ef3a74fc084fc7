# SPDX-License-Identifier: Apache-2.0
# The domain floor: what a robot is. The robot description (URDF + sidecar,
# or the paper's arm in its own form) and its checks, the channel layout it
# implies, the calibration file, the estimation math, and the plugin
# harness. The engine (core/) below it knows no robot; plugins, drivers and
# tools above it use it.

# The plugin SDK: the engine's headers and the robot's (robot.h, arm.hpp,
# channels.hpp, paper_arm.h, testing/harness.hpp), installed side by side.
add_library(strainflow_sdk INTERFACE)
add_library(strainflow::sdk ALIAS strainflow_sdk)
set_target_properties(strainflow_sdk PROPERTIES EXPORT_NAME sdk)
target_include_directories(strainflow_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(strainflow_sdk INTERFACE strainflow::engine_sdk)

# Robots, calibrations, the RobotSource the engine resolves graphs with
# (src/robot_files.hpp) and the plugin harness: installed and exported as
# strainflow::model, what a plugin built out of tree tests with.
add_library(strainflow_model STATIC
  src/robot.cpp
  src/robot_beam.cpp
  src/robot_model.cpp
  src/robot_abi.cpp
  src/paper_form.cpp
  src/robot_urdf.cpp
  src/calibration.cpp
  src/robot_files.cpp
  src/harness.cpp)
add_library(strainflow::model ALIAS strainflow_model)
set_target_properties(strainflow_model PROPERTIES EXPORT_NAME model)
target_include_directories(strainflow_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)  # "model/src/robot.hpp"
target_link_libraries(strainflow_model PUBLIC strainflow::sdk strainflow::core PRIVATE yaml-cpp PkgConfig::URDFDOM)

# The estimator math shared by the stage plugins, the tests and the
# benchmarks (headers only, not installed).
add_library(strainflow_estimation INTERFACE)
target_include_directories(strainflow_estimation INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/estimation/include)
target_link_libraries(strainflow_estimation INTERFACE strainflow::sdk Eigen3::Eigen)

install(DIRECTORY include/strainflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
install(TARGETS strainflow_sdk strainflow_model EXPORT strainflowTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

if(STRAINFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
