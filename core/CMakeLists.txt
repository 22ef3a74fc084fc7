configure_file(include/strainflow/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/strainflow/version.h @ONLY)

# The SDK: headers only, what a plugin compiles against.
add_library(strainflow_sdk INTERFACE)
add_library(strainflow::sdk ALIAS strainflow_sdk)
set_target_properties(strainflow_sdk PROPERTIES EXPORT_NAME sdk)
target_compile_features(strainflow_sdk INTERFACE cxx_std_20)
target_include_directories(strainflow_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

# The recording format: for the record sink, the replay driver and convert.
add_library(strainflow_recording STATIC src/recording.cpp)
target_link_libraries(strainflow_recording PUBLIC strainflow::sdk)

# The engine, as a library for the CLI, the tests and the benchmarks.
add_library(strainflow_core STATIC
  src/config_error.cpp
  src/robot.cpp
  src/loader.cpp
  src/graph.cpp
  src/engine.cpp
  src/stats.cpp)
target_include_directories(strainflow_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(strainflow_core PUBLIC strainflow::sdk yaml-cpp Boost::headers Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(strainflow_core PRIVATE
  STRAINFLOW_BUILD_PLUGIN_DIR="${STRAINFLOW_BUILD_PLUGIN_DIR}"
  STRAINFLOW_INSTALL_PLUGIN_DIR="${STRAINFLOW_INSTALL_PLUGIN_DIR}")

add_executable(strainflow src/main.cpp src/dds_tools.cpp src/convert.cpp src/udp_send.cpp)
target_link_libraries(strainflow PRIVATE strainflow_core strainflow_dds strainflow_recording)
install(TARGETS strainflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/strainflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/strainflow/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/strainflow)

# The driver conformance suite (installed, for out-of-tree drivers too).
add_executable(strainflow-conformance src/conformance.cpp)
target_link_libraries(strainflow-conformance PRIVATE strainflow_core)
install(TARGETS strainflow-conformance RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The CMake package: find_package(strainflow) for drivers built out of tree.
include(CMakePackageConfigHelpers)
set(STRAINFLOW_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/strainflow)
install(TARGETS strainflow_sdk EXPORT strainflowTargets)
install(EXPORT strainflowTargets NAMESPACE strainflow:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/strainflow)
configure_package_config_file(cmake/strainflowConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/strainflowConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/strainflow
  PATH_VARS CMAKE_INSTALL_BINDIR STRAINFLOW_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/strainflowConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/strainflowConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/strainflowConfigVersion.cmake
              cmake/StrainflowPlugin.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/strainflow)
install(FILES ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link.yaml DESTINATION ${STRAINFLOW_INSTALL_DATADIR}/robots)
