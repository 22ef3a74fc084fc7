configure_file(include/strainflow/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/strainflow/version.h @ONLY)

# The SDK: headers only, what a plugin compiles against.
add_library(strainflow_sdk INTERFACE)
add_library(strainflow::sdk ALIAS strainflow_sdk)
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
