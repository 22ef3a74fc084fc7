# SPDX-License-Identifier: Apache-2.0
strainflow_add_plugin(sim SOURCES sim/sim_arm.cpp LIBS Eigen3::Eigen DEFINITIONS SF_SIM_PAPER)  # sim_arm for the paper's graphs
strainflow_add_plugin(sim_arm SOURCES sim/sim_arm.cpp LIBS Eigen3::Eigen)
strainflow_add_plugin(replay SOURCES replay/replay.cpp LIBS strainflow_formats)
strainflow_add_plugin(dds_in SOURCES dds/dds_driver.cpp LIBS strainflow::dds)
strainflow_add_plugin(udp SOURCES udp/udp_driver.cpp LIBS strainflow::udp_packet)
strainflow_add_plugin(serial SOURCES serial/serial_driver.cpp LIBS strainflow::serial)
strainflow_add_plugin(modbus SOURCES modbus/modbus_driver.cpp LIBS PkgConfig::LIBMODBUS)
add_subdirectory(template)

# Every driver in the tree passes the conformance suite.
if(STRAINFLOW_BUILD_TESTS)
  strainflow_add_conformance_test(conformance_sim sf_sim)
  strainflow_add_conformance_test(conformance_sim_arm sf_sim_arm)
  strainflow_add_conformance_test(conformance_replay sf_replay
    ARGS --set path=${PROJECT_SOURCE_DIR}/pipeline_configs/data/sample_scans.csv)
  strainflow_add_conformance_test(conformance_udp sf_udp ARGS --set port=5699 --silent-ok)
  strainflow_add_conformance_test(conformance_modbus sf_modbus ARGS --set port=5698 --silent-ok)
  strainflow_add_conformance_test(conformance_dds_in sf_dds_in ARGS --silent-ok
    ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/pipeline_configs/cyclonedds-loopback.xml")
endif()

# Each driver's own tests, in its folder.
if(STRAINFLOW_BUILD_TESTS)
  add_subdirectory(replay/tests)
  add_subdirectory(udp/tests)
  add_subdirectory(serial/tests)
endif()
