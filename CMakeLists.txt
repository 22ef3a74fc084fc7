cmake_minimum_required(VERSION 3.22)
project(strainflow VERSION 0.1.0 LANGUAGES C CXX)

option(STRAINFLOW_BUILD_TESTS "Build the test suite" ON)
option(STRAINFLOW_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(STRAINFLOW_WERROR "Treat warnings as errors" OFF)
set(STRAINFLOW_SANITIZER "" CACHE STRING "Build with a sanitizer: thread, address (with undefined), or empty")
set_property(CACHE STRAINFLOW_SANITIZER PROPERTY STRINGS "" thread address)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(STRAINFLOW_CCACHE ccache)
if(STRAINFLOW_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${STRAINFLOW_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${STRAINFLOW_CCACHE})
endif()

# One set of flags for every target, host and plugins alike: Eigen's
# alignment assumptions must agree on both sides (shared/STYLE.md).
# -Wno-restrict: GCC 12 false positives in std::string concatenation.
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers -Wno-restrict)
if(STRAINFLOW_WERROR)
  add_compile_options(-Werror)
endif()
if(STRAINFLOW_SANITIZER STREQUAL "thread")
  add_compile_options(-fsanitize=thread -g -O1)
  add_link_options(-fsanitize=thread)
elseif(STRAINFLOW_SANITIZER STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g -O1)
  add_link_options(-fsanitize=address,undefined)
elseif(NOT STRAINFLOW_SANITIZER STREQUAL "")
  message(FATAL_ERROR "STRAINFLOW_SANITIZER must be thread, address or empty, found '${STRAINFLOW_SANITIZER}'")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Threads REQUIRED)

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(STRAINFLOW_BUILD_PLUGIN_DIR ${CMAKE_BINARY_DIR}/lib/strainflow/plugins)
set(STRAINFLOW_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_FULL_LIBDIR}/strainflow/plugins)

include(core/cmake/StrainflowPlugin.cmake)
# In the tree, the conformance suite and the default robot come from here.
set(STRAINFLOW_CONFORMANCE $<TARGET_FILE:strainflow-conformance>)
set(STRAINFLOW_DEFAULT_ROBOT ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link.yaml)

if(STRAINFLOW_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(daq_drivers)
if(STRAINFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(STRAINFLOW_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()
