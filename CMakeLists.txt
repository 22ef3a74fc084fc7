# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.22)
project(strainflow VERSION 0.1.0 LANGUAGES C CXX)

option(STRAINFLOW_BUILD_TESTS "Build the test suite" ON)
option(STRAINFLOW_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(STRAINFLOW_WERROR "Treat warnings as errors" OFF)
option(STRAINFLOW_FUZZ "Build the libFuzzer targets (clang; everything with ASan and UBSan)" OFF)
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
# alignment assumptions must agree on both sides (docs/architecture.md).
# -Wno-restrict: GCC 12 false positives in std::string concatenation
# (clang has no such warning, and would warn of the unknown option).
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict)
endif()
if(STRAINFLOW_WERROR)
  add_compile_options(-Werror)
endif()
# GCC's -Wmaybe-uninitialized is unreliable on code the sanitizers
# instrument at -O1 (std::regex's std::function in libstdc++ 12 is flagged
# under ASan); the Release build keeps the warning.
if(NOT STRAINFLOW_SANITIZER STREQUAL "" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-maybe-uninitialized)
endif()
# Sanitizer builds keep line tables only (-g1: a report's stack has its
# files and lines; nothing reads local variables' debug info).
if(STRAINFLOW_SANITIZER STREQUAL "thread")
  add_compile_options(-fsanitize=thread -g1 -O1)
  add_link_options(-fsanitize=thread)
elseif(STRAINFLOW_SANITIZER STREQUAL "address")
  # UBSan without its alignment and null checks: with ASan they more than
  # doubled the build (GCC 12: chain.cpp 174 -> 78 s, the view's
  # ws_session.cpp 244 -> 138 s with -g1), ASan itself reports a null
  # dereference, and the fuzz build below, which runs the file and packet
  # parsers on hostile bytes, keeps both checks.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=alignment,null -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -g1 -O1)
  add_link_options(-fsanitize=address,undefined)
elseif(STRAINFLOW_FUZZ)
  # Coverage for the fuzzer in every library and plugin; the fuzz targets
  # add -fsanitize=fuzzer (its main) themselves.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g1 -O1)
  add_link_options(-fsanitize=address,undefined)
elseif(NOT STRAINFLOW_SANITIZER STREQUAL "")
  message(FATAL_ERROR "STRAINFLOW_SANITIZER must be thread, address or empty, found '${STRAINFLOW_SANITIZER}'")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBMODBUS REQUIRED IMPORTED_TARGET GLOBAL libmodbus)
# URDF robots: urdfdom decides what a URDF is; TinyXML (what urdfdom
# parses with) gives each element's line.
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET GLOBAL urdfdom tinyxml)

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(STRAINFLOW_BUILD_PLUGIN_DIR ${CMAKE_BINARY_DIR}/lib/strainflow/plugins)
set(STRAINFLOW_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_FULL_LIBDIR}/strainflow/plugins)

include(core/cmake/StrainflowPlugin.cmake)
include(cmake/StrainflowNpm.cmake)
# In the tree, the conformance suite and the default robot come from here.
set(STRAINFLOW_CONFORMANCE $<TARGET_FILE:strainflow-conformance>)
set(STRAINFLOW_DEFAULT_ROBOT ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml)
set(STRAINFLOW_EXAMPLE_ROBOTS ${PROJECT_SOURCE_DIR}/pipeline_configs/robots)

if(STRAINFLOW_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(tests/cmake/StrainflowTest.cmake)
  # What only the tests need from outside (npm packages): built by
  # scripts/test.sh, never by a plain build.
  add_custom_target(strainflow_test_deps)
endif()

# The floors, each using only those before it: core (the engine, which
# knows no robot), model (what a robot is: its description, channels,
# calibration, the estimation math, the plugin SDK's robot half and the
# harness), formats (what plugins, drivers and tools share on the wire or
# on disk), plugins and daq_drivers, tools (the executables).
add_subdirectory(core)
add_subdirectory(model)
add_subdirectory(formats)
add_subdirectory(plugins)
add_subdirectory(daq_drivers)
add_subdirectory(tools)
# The Python module loads into Debian's python3, which a sanitizer's runtime
# would have to come first in: Release builds only.
if(STRAINFLOW_SANITIZER STREQUAL "" AND NOT STRAINFLOW_FUZZ)
  add_subdirectory(python)
endif()
if(STRAINFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(STRAINFLOW_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()
if(STRAINFLOW_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
endif()

# The CMake package: find_package(strainflow) for plugins and drivers built
# out of tree: strainflow::sdk, ::core (the plugin harness), ::recording,
# ::udp_packet, ::dds, the conformance suite and the default robot.
include(CMakePackageConfigHelpers)
set(STRAINFLOW_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/strainflow)
install(EXPORT strainflowTargets NAMESPACE strainflow:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/strainflow)
configure_package_config_file(core/cmake/strainflowConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/strainflowConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/strainflow
  PATH_VARS CMAKE_INSTALL_BINDIR STRAINFLOW_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/strainflowConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/strainflowConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/strainflowConfigVersion.cmake
              core/cmake/StrainflowPlugin.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/strainflow)
install(FILES ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml
              ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link.urdf
        DESTINATION ${STRAINFLOW_INSTALL_DATADIR}/robots)

# What the Debian package adds to the install: docs, example graphs, the
# service (scripts/package.sh, cmake/StrainflowPackage.cmake).
install(DIRECTORY pipeline_configs/ DESTINATION ${STRAINFLOW_INSTALL_DATADIR}/pipeline_configs)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
install(FILES packaging/debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
find_program(STRAINFLOW_GZIP gzip REQUIRED)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/changelog.Debian.gz
  COMMAND ${STRAINFLOW_GZIP} -9nc ${PROJECT_SOURCE_DIR}/packaging/debian/changelog > ${CMAKE_BINARY_DIR}/changelog.Debian.gz
  DEPENDS packaging/debian/changelog)
add_custom_target(debian_changelog ALL DEPENDS ${CMAKE_BINARY_DIR}/changelog.Debian.gz)
install(FILES ${CMAKE_BINARY_DIR}/changelog.Debian.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES packaging/systemd/strainflow@.service DESTINATION lib/systemd/system)
install(FILES packaging/systemd/realtime.conf DESTINATION ${STRAINFLOW_INSTALL_DATADIR}/systemd)
install(FILES packaging/rig.yaml DESTINATION ${STRAINFLOW_INSTALL_DATADIR})
include(cmake/StrainflowPackage.cmake)
