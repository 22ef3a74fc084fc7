# SPDX-License-Identifier: Apache-2.0
# The strainflow CLI: main.cpp dispatches, each subcommand in a file of its own.
add_executable(strainflow
  main.cpp
  cli.cpp
  cmd_run.cpp
  fleet.cpp
  cmd_stress.cpp
  cmd_validate.cpp
  cmd_plugins.cpp
  dds_tools.cpp
  convert.cpp
  cmd_calibrate.cpp
  calibrate_report.cpp
  calibrate_input.cpp
  calibrate_fit.cpp
  cmd_doctor.cpp
  signals.cpp
  udp_send.cpp)
target_link_libraries(strainflow PRIVATE strainflow_model strainflow::dds strainflow::recording strainflow_formats strainflow::udp_packet strainflow::serial
                                         strainflow_estimation strainflow_ros2_msgs)
target_compile_definitions(strainflow PRIVATE STRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# calibrate --plot runs this beside the binary (build tree) or from the share folder (installed).
configure_file(calibrate_plot.py ${CMAKE_BINARY_DIR}/bin/calibrate_plot.py COPYONLY)
install(PROGRAMS calibrate_plot.py DESTINATION ${CMAKE_INSTALL_DATADIR}/strainflow)
install(TARGETS strainflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
