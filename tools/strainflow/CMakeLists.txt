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
  udp_send.cpp)
target_link_libraries(strainflow PRIVATE strainflow_core strainflow::dds strainflow::recording strainflow_formats strainflow::udp_packet)
install(TARGETS strainflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
