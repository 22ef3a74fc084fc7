strainflow_add_plugin(sim SOURCES sim/sim.cpp)
strainflow_add_plugin(replay SOURCES replay/replay.cpp LIBS strainflow_recording)
strainflow_add_plugin(dds_in SOURCES dds/dds_driver.cpp LIBS strainflow_dds)
strainflow_add_plugin(udp SOURCES udp/udp_driver.cpp)
