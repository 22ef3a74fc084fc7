# SPDX-License-Identifier: Apache-2.0
# What several plugins, drivers and tools share on the wire or on disk.
# Each library here is installed and exported by the CMake package, so a
# plugin built out of tree can use it the way the in-tree ones do.

# The recording format (.sfrec): the record sink, the replay driver, convert;
# and the rules every Scan CSV reader shares (scan_csv.hpp). zlib's CRC-32
# (the recordings' and MCAP's checksum) is much faster than a table loop.
pkg_check_modules(ZLIB REQUIRED zlib)
add_library(strainflow_recording STATIC recording/recording.cpp)
add_library(strainflow::recording ALIAS strainflow_recording)
set_target_properties(strainflow_recording PROPERTIES EXPORT_NAME recording)
target_include_directories(strainflow_recording PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/recording/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(strainflow_recording PUBLIC strainflow::sdk PRIVATE ${ZLIB_LINK_LIBRARIES})
target_include_directories(strainflow_recording PRIVATE ${ZLIB_INCLUDE_DIRS})
install(FILES recording/include/strainflow/recording.hpp recording/include/strainflow/scan_csv.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/strainflow)

# The UDP packet of a networked ADC: the udp driver and udp-send (header only).
add_library(strainflow_udp_packet INTERFACE)
add_library(strainflow::udp_packet ALIAS strainflow_udp_packet)
set_target_properties(strainflow_udp_packet PROPERTIES EXPORT_NAME udp_packet)
target_include_directories(strainflow_udp_packet INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/strainflow/udp>)
target_link_libraries(strainflow_udp_packet INTERFACE strainflow::sdk)
install(FILES udp/udp_packet.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/strainflow/udp)

# The serial boards' wire formats, their clock and the port (header only):
# the serial driver, its tests' board emulator, strainflow doctor and the
# fuzz target. Not part of the SDK.
add_library(strainflow_serial INTERFACE)
add_library(strainflow::serial ALIAS strainflow_serial)
target_include_directories(strainflow_serial INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(strainflow_serial INTERFACE Boost::headers)
# Boost.Asio's atomic_thread_fence, which ThreadSanitizer cannot model
# (-Wtsan): the port is only opened and set up through Asio, on the
# driver's thread, and never run on an io_context.
if(STRAINFLOW_SANITIZER STREQUAL "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(strainflow_serial INTERFACE -Wno-tsan)
endif()

# DDS: the generated topic types and the helpers (topics, QoS parsing,
# errors) that the dds sink, the dds_in driver and echo/monitor share. The
# generated C source compiles into this library; users get the header.
# ros2_types.idl: the ROS 2 messages as ROS 2 puts them on the wire (the
# ros2 sink, and the Fast DDS peer test, which generates its own code from
# the same files).
idlc_generate(TARGET strainflow_dds_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/dds/strainflow_types.idl
              ${CMAKE_CURRENT_SOURCE_DIR}/dds/ros2_types.idl DEFAULT_EXTENSIBILITY final)
add_library(strainflow_dds STATIC dds/dds_common.cpp ${CMAKE_CURRENT_BINARY_DIR}/strainflow_types.c
            ${CMAKE_CURRENT_BINARY_DIR}/ros2_types.c)
add_library(strainflow::dds ALIAS strainflow_dds)
set_target_properties(strainflow_dds PROPERTIES EXPORT_NAME dds)
add_dependencies(strainflow_dds strainflow_dds_idl_generate)
target_link_libraries(strainflow_dds PUBLIC CycloneDDS::ddsc strainflow::sdk)
target_include_directories(strainflow_dds PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/strainflow/dds>)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/strainflow_types.c ${CMAKE_CURRENT_BINARY_DIR}/ros2_types.c
                            PROPERTIES COMPILE_OPTIONS "-w" GENERATED TRUE)
install(FILES dds/dds_common.hpp dds/dds_params.hpp dds/strainflow_types.idl dds/ros2_types.idl
        ${CMAKE_CURRENT_BINARY_DIR}/strainflow_types.h ${CMAKE_CURRENT_BINARY_DIR}/ros2_types.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/strainflow/dds)

install(TARGETS strainflow_recording strainflow_udp_packet strainflow_dds EXPORT strainflowTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# MCAP (mcap.dev), written from the specification: the mcap sink, convert
# and replay; chunks compressed with zstd or lz4.
# (Plain library paths and the header-only nlohmann-json from /usr/include:
# the installed package then names no target a user's project lacks.)
pkg_check_modules(ZSTD REQUIRED libzstd)
pkg_check_modules(LZ4 REQUIRED liblz4)
add_library(strainflow_mcap STATIC mcap/mcap_records.cpp mcap/mcap_writer.cpp mcap/mcap_reader.cpp mcap/mcap_scans.cpp)
add_library(strainflow::mcap ALIAS strainflow_mcap)
set_target_properties(strainflow_mcap PROPERTIES EXPORT_NAME mcap)
target_include_directories(strainflow_mcap PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/mcap/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(strainflow_mcap PUBLIC strainflow::recording PRIVATE ${ZSTD_LINK_LIBRARIES} ${LZ4_LINK_LIBRARIES})
install(FILES mcap/include/strainflow/mcap.hpp mcap/include/strainflow/mcap_scans.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/strainflow)
install(TARGETS strainflow_mcap EXPORT strainflowTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The MCAP files checked by an independent reader (Foxglove's @mcap/core, npm).
if(STRAINFLOW_BUILD_TESTS)
  strainflow_npm_ci(mcap_npm ${CMAKE_CURRENT_SOURCE_DIR}/mcap/tests ${CMAKE_BINARY_DIR}/mcap-npm TEST)
  if(mcap_npm_NODE_MODULES)
    configure_file(mcap/tests/mcap_check.mjs ${CMAKE_BINARY_DIR}/mcap-npm/mcap_check.mjs COPYONLY)
    find_program(STRAINFLOW_DEBIAN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
    add_test(NAME mcap_roundtrip
      COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mcap/tests/mcap_test.py $<TARGET_FILE:strainflow>
              ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml ${CMAKE_CURRENT_BINARY_DIR}/mcap-work
              ${STRAINFLOW_NODE} ${CMAKE_BINARY_DIR}/mcap-npm/mcap_check.mjs)
    set_tests_properties(mcap_roundtrip PROPERTIES LABELS "integration;mcap" TIMEOUT 400)
    # The files as ROS 2 bags: every topic decoded by Foxglove's ROS 2 libraries.
    add_test(NAME mcap_ros2_bag
      COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mcap/tests/bag_test.py $<TARGET_FILE:strainflow>
              ${PROJECT_SOURCE_DIR}/pipeline_configs ${CMAKE_CURRENT_BINARY_DIR}/bag-work
              ${STRAINFLOW_NODE} ${CMAKE_BINARY_DIR}/mcap-npm/mcap_check.mjs)
    set_tests_properties(mcap_ros2_bag PROPERTIES LABELS "integration;mcap" TIMEOUT 300)
  endif()
endif()

# HDF5 (.h5): convert writes and reads it; h5py and MATLAB read it.
# libdeflate compresses the chunks (the zlib stream HDF5's deflate filter
# reads), several times faster than zlib at the same ratio.
find_package(HDF5 REQUIRED COMPONENTS C)
pkg_check_modules(LIBDEFLATE REQUIRED libdeflate)
add_library(strainflow_hdf5 STATIC hdf5/hdf5_common.cpp hdf5/hdf5_write.cpp hdf5/hdf5_parse.cpp hdf5/hdf5_scans.cpp)
add_library(strainflow::hdf5 ALIAS strainflow_hdf5)
target_include_directories(strainflow_hdf5 PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/hdf5/include>
                                           PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(strainflow_hdf5 PUBLIC strainflow::recording PRIVATE ${HDF5_C_LIBRARIES} ${LIBDEFLATE_LINK_LIBRARIES})
# Any of them by content: convert and the Python module read through this.
add_library(strainflow_formats STATIC open/open_scans.cpp)
target_include_directories(strainflow_formats PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/open/include>)
target_link_libraries(strainflow_formats PUBLIC strainflow::mcap strainflow::hdf5)

if(STRAINFLOW_BUILD_TESTS)
  find_program(STRAINFLOW_DEBIAN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  add_test(NAME hdf5_h5py
    COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/hdf5/tests/h5_test.py $<TARGET_FILE:strainflow>
            ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml ${CMAKE_CURRENT_BINARY_DIR}/hdf5-work)
  set_tests_properties(hdf5_h5py PROPERTIES LABELS "integration;hdf5" TIMEOUT 300)
endif()

# The arm as ROS 2 messages (ros2/ros2_arm.hpp): one definition for the
# ros2 sink (on the DDS wire), the mcap sink and convert (bags,
# ros2/ros2_bag.hpp). Not part of the SDK.
add_library(strainflow_ros2_msgs STATIC ros2/ros2_arm.cpp ros2/ros2_bag.cpp)
target_include_directories(strainflow_ros2_msgs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(strainflow_ros2_msgs PUBLIC strainflow::dds strainflow::mcap strainflow_estimation PRIVATE yaml-cpp)
