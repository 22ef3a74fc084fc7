# SPDX-License-Identifier: Apache-2.0
# Test plugins: separate shared objects the loader and the engine tests load
# on purpose (good, wrong ABI, throwing create, no symbol, a counter driver,
# a slow sink, structured parameters, an ABI 1.2 plugin). Kept out of the
# build's plugin folder. strainflow_test() is in cmake/StrainflowTest.cmake.
set(_i 1)
foreach(name IN LISTS STRAINFLOW_TEST_PLUGINS)
  strainflow_add_plugin(${name} SOURCES plugins/test_plugins.cpp DEFINITIONS TEST_PLUGIN=${_i}
    OUTPUT_DIRECTORY ${STRAINFLOW_TEST_PLUGIN_DIR} NO_INSTALL)
  math(EXPR _i "${_i} + 1")
endforeach()

# The hostile plugin kit (plugins/hostile_plugins.cpp): each case a shared
# object lying in one field of its descriptor, schema or channel table, in
# a folder of its own (the test plugins' folder stays sound).
set(STRAINFLOW_HOSTILE_DIR ${CMAKE_BINARY_DIR}/tests/hostile-plugins)
set(STRAINFLOW_HOSTILE_CASES 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 20 21 22 23 24 25 26 27 28)
add_library(strainflow_hostile_base OBJECT plugins/hostile_base.cpp)
target_link_libraries(strainflow_hostile_base PRIVATE strainflow::sdk)
set_target_properties(strainflow_hostile_base PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                                         VISIBILITY_INLINES_HIDDEN ON)
set(_hostile_targets)
foreach(k IN LISTS STRAINFLOW_HOSTILE_CASES)
  strainflow_add_plugin(thostile${k} SOURCES plugins/hostile_plugins.cpp $<TARGET_OBJECTS:strainflow_hostile_base>
    DEFINITIONS HOSTILE=${k} STRAINFLOW_HOSTILE_NAME="thostile${k}" OUTPUT_DIRECTORY ${STRAINFLOW_HOSTILE_DIR} NO_INSTALL)
  target_include_directories(sf_thostile${k} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/plugins)
  list(APPEND _hostile_targets sf_thostile${k})
endforeach()

strainflow_test(test_queue SOURCES unit/test_queue.cpp LABELS "unit;tsan")
strainflow_test(test_loader SOURCES unit/test_loader.cpp LABELS "unit;abi")
strainflow_test(test_hostile_plugins SOURCES unit/test_hostile_plugins.cpp LABELS "unit;abi")
target_compile_definitions(test_hostile_plugins PRIVATE STRAINFLOW_HOSTILE_DIR="${STRAINFLOW_HOSTILE_DIR}")
add_dependencies(test_hostile_plugins strainflow sf_sim ${_hostile_targets})
strainflow_test(test_graph SOURCES unit/test_graph.cpp LABELS "unit;abi")
strainflow_test(test_harness SOURCES unit/test_harness.cpp LABELS "unit")
strainflow_test(test_balancer SOURCES unit/test_balancer.cpp LABELS "unit")
strainflow_test(test_robot SOURCES unit/test_robot.cpp LABELS "unit")
strainflow_test(test_kinematics SOURCES unit/test_kinematics.cpp LABELS "unit")
# The simulator's own kinematics is what the chain for any arm is checked against.
target_link_libraries(test_kinematics PRIVATE Eigen3::Eigen)
strainflow_test(test_kin_block SOURCES unit/test_kin_block.cpp LABELS "unit")
target_link_libraries(test_kin_block PRIVATE Eigen3::Eigen)
# As the chain plugin builds (plugins/CMakeLists.txt): KinChain compared as it runs there.
target_compile_definitions(test_kin_block PRIVATE EIGEN_DONT_VECTORIZE)
strainflow_test(test_engine SOURCES integration/test_engine.cpp LABELS "integration;tsan")
# Besides the test plugins: the sim, csv and null, and the real stages (the
# AVX2 kernels' and the balancer's tests run them).
add_dependencies(test_engine sf_sim sf_condition sf_lagrange sf_chain sf_global sf_csv sf_null)
# Alone: its balancer cases decide moves from measured stage costs, which
# a test running beside them on the other core can turn (two moves for one).
set_tests_properties(test_engine PROPERTIES RUN_SERIAL TRUE)
strainflow_test(test_cli SOURCES integration/test_cli.cpp LABELS "integration")
# The CLI tests run the real plugins through the real binary.
add_dependencies(test_cli strainflow sf_sim sf_replay sf_condition sf_lagrange sf_chain sf_global sf_csv sf_null)
strainflow_test(test_dds SOURCES integration/test_dds.cpp LABELS "integration;dds")
add_dependencies(test_dds strainflow sf_sim sf_dds sf_dds_in sf_condition sf_lagrange sf_chain sf_global)
# DDS traffic stays on loopback; processes of the test find each other there.
set_tests_properties(test_dds PROPERTIES
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/pipeline_configs/cyclonedds-loopback.xml"
  RUN_SERIAL TRUE)
strainflow_test(test_hostile SOURCES integration/test_hostile.cpp LABELS "integration")
add_dependencies(test_hostile strainflow sf_sim sf_record sf_replay sf_csv sf_condition sf_lagrange sf_chain sf_global)
strainflow_test(test_recording SOURCES integration/test_recording.cpp LABELS "integration")
target_link_libraries(test_recording PRIVATE strainflow_recording)
add_dependencies(test_recording strainflow sf_sim sf_sim_arm sf_lagrange sf_chain sf_record sf_replay sf_csv)
strainflow_test(test_readers_hostile SOURCES integration/test_readers_hostile.cpp LABELS "integration;mcap;hdf5")
target_link_libraries(test_readers_hostile PRIVATE strainflow_formats strainflow::mcap)
add_dependencies(test_readers_hostile strainflow sf_sim_arm sf_lagrange sf_chain sf_record)
strainflow_test(test_condition_cli SOURCES integration/test_condition_cli.cpp LABELS "integration")
add_dependencies(test_condition_cli strainflow sf_sim sf_condition sf_lagrange sf_chain sf_global sf_csv)
strainflow_test(test_udp SOURCES integration/test_udp.cpp LABELS "integration")
add_dependencies(test_udp strainflow sf_udp sf_csv)
strainflow_test(test_modbus SOURCES integration/test_modbus.cpp LABELS "integration")
target_link_libraries(test_modbus PRIVATE PkgConfig::LIBMODBUS)
add_dependencies(test_modbus strainflow sf_modbus sf_csv)
strainflow_test(test_arms SOURCES integration/test_arms.cpp LABELS "integration")
add_dependencies(test_arms strainflow sf_sim_arm sf_lagrange sf_poly sf_chain sf_csv sf_ros2_joints)
strainflow_test(test_any_arm SOURCES integration/test_any_arm.cpp LABELS "integration")
add_dependencies(test_any_arm strainflow sf_template sf_sim_arm sf_condition sf_lagrange sf_ko sf_poly sf_modal sf_chain
                 sf_global sf_ros2_joints sf_csv sf_record sf_mcap sf_null sf_dds sf_ros2 sf_view)
# DDS traffic stays on loopback (the dds, ros2 and ros2_joints cases, on a domain of the test's own).
set_tests_properties(test_any_arm PROPERTIES
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/pipeline_configs/cyclonedds-loopback.xml")
strainflow_test(test_sim SOURCES integration/test_sim.cpp LABELS "integration")
add_dependencies(test_sim strainflow sf_sim sf_condition sf_lagrange sf_chain sf_global sf_csv)
strainflow_test(test_vibration SOURCES integration/test_vibration.cpp LABELS "integration")
add_dependencies(test_vibration strainflow sf_sim sf_condition sf_lagrange sf_modal sf_csv)

# Soak (label soak): 20 s at 10 kHz in CI; STRAINFLOW_SOAK_SECONDS=600 for the full run.
strainflow_test(test_soak SOURCES integration/test_soak.cpp LABELS "integration;soak")
add_dependencies(test_soak strainflow sf_sim sf_condition sf_lagrange sf_chain sf_global sf_null)
set_tests_properties(test_soak PROPERTIES TIMEOUT 900)

# Three hosts on their own network stacks (network namespaces and a bridge
# the test makes and removes; root only, skipped with the reason otherwise).
find_program(STRAINFLOW_DEBIAN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME netns_three_hosts
  COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/netns_test.py $<TARGET_FILE:strainflow>
          ${PROJECT_SOURCE_DIR}/pipeline_configs ${CMAKE_CURRENT_BINARY_DIR}/netns-work)
set_tests_properties(netns_three_hosts PROPERTIES LABELS "integration;dds;netns" TIMEOUT 180 SKIP_RETURN_CODE 77)

# A fleet: four arms in one process (--robots), two estimator processes,
# echo and monitor, on a domain of the test's own.
add_test(NAME fleet_four_arms
  COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/fleet_test.py $<TARGET_FILE:strainflow>
          ${PROJECT_SOURCE_DIR}/pipeline_configs ${CMAKE_CURRENT_BINARY_DIR}/fleet-work 62)
set_tests_properties(fleet_four_arms PROPERTIES LABELS "integration;dds;fleet" TIMEOUT 180 RUN_SERIAL TRUE)

# A second DDS implementation (Fast DDS) as the independent peer of the
# ros2 sink and of dds_in (Release builds: the sanitizer runs cover the
# plugins' own tests).
if(STRAINFLOW_SANITIZER STREQUAL "" AND NOT STRAINFLOW_FUZZ)
  add_subdirectory(fastdds)
  if(TARGET fastdds_peer)
    add_test(NAME ros2_fastdds_interop
      COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/fastdds/ros2_interop_test.py
              $<TARGET_FILE:strainflow> $<TARGET_FILE:fastdds_peer> ${PROJECT_SOURCE_DIR}/pipeline_configs
              ${CMAKE_CURRENT_BINARY_DIR}/ros2-work 61)
    set_tests_properties(ros2_fastdds_interop PROPERTIES LABELS "integration;dds;ros2" TIMEOUT 240 RUN_SERIAL TRUE)
    add_dependencies(fastdds_peer strainflow sf_sim sf_sim_arm sf_ros2 sf_dds_in sf_replay sf_condition sf_lagrange sf_chain sf_global sf_csv)
  endif()
endif()

# strainflow calibrate against the sim's own hardware errors (label calibrate).
add_test(NAME calibrate_sim
  COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/calibrate_test.py $<TARGET_FILE:strainflow>
          ${PROJECT_SOURCE_DIR}/pipeline_configs/robots ${CMAKE_CURRENT_BINARY_DIR}/calibrate-work)
set_tests_properties(calibrate_sim PROPERTIES LABELS "integration;calibrate" TIMEOUT 300)
# A lab's campaign (shunt, zero, tracker) over five rigs, against the sim's truth.
add_test(NAME calibrate_campaign
  COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/calibrate_campaign_test.py
          $<TARGET_FILE:strainflow> ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml
          ${CMAKE_CURRENT_BINARY_DIR}/calibrate-campaign-work)
# (label long: the Release run only; calibrate_sim covers the same code under the sanitizers)
set_tests_properties(calibrate_campaign PROPERTIES LABELS "integration;calibrate;long" TIMEOUT 600)

# The Debian package (label package, Release builds): cpack, lintian, an
# apt-get install into a clean debootstrapped root, the installed CLI and
# plugins as the service's user, systemd-analyze verify of the unit.
if(STRAINFLOW_SANITIZER STREQUAL "" AND NOT STRAINFLOW_FUZZ)
  add_test(NAME debian_package
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/package_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/package-work)
  # Alone: debootstrap and apt load the machine, and other tests measure time.
  set_tests_properties(debian_package PROPERTIES LABELS "package" TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()

# An .h5 of 200,000 channels (h5py writes it): read in seconds.
add_test(NAME h5_wide COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/h5_wide_test.py
                              $<TARGET_FILE:strainflow> ${CMAKE_CURRENT_BINARY_DIR}/h5-wide-work)
set_tests_properties(h5_wide PROPERTIES LABELS "integration;hdf5" TIMEOUT 120)

# Every plugin the product installs exports its descriptor and nothing else.
add_test(NAME plugin_symbols COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/plugin_symbols_test.sh
                                     ${STRAINFLOW_BUILD_PLUGIN_DIR})
set_tests_properties(plugin_symbols PROPERTIES LABELS "unit;abi" TIMEOUT 60)

# Where the package test's clean root comes from, on each apt layout a Debian 12 may have.
add_test(NAME debian_mirror COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/debian_mirror_test.sh)
set_tests_properties(debian_mirror PROPERTIES LABELS "unit;package" TIMEOUT 60)

# SIGHUP reload of a running graph: accepted, refused, a new driver; no scan lost.
add_test(NAME reload_sighup
  COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/reload_test.py $<TARGET_FILE:strainflow>
          ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml ${CMAKE_CURRENT_BINARY_DIR}/reload-work)
set_tests_properties(reload_sighup PROPERTIES LABELS "integration;reload" TIMEOUT 120)
# SIGHUP after the robot's URDF changed: every node anew, the estimate on the new geometry.
add_test(NAME reload_robot
  COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/reload_robot_test.py
          $<TARGET_FILE:strainflow> ${PROJECT_SOURCE_DIR}/pipeline_configs/robots ${CMAKE_CURRENT_BINARY_DIR}/reload-robot-work)
set_tests_properties(reload_robot PROPERTIES LABELS "integration;reload" TIMEOUT 120)

# strainflow doctor against machines made wrong on purpose (root: users' limits, a tmpfs).
add_test(NAME doctor_machine
  COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/integration/doctor_test.py $<TARGET_FILE:strainflow>
          ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml ${CMAKE_CURRENT_BINARY_DIR}/doctor-work
          $<TARGET_FILE:serial_board>)
set_tests_properties(doctor_machine PROPERTIES LABELS "integration;doctor" TIMEOUT 120 SKIP_RETURN_CODE 77)
