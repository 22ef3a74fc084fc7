strainflow_add_plugin(sim SOURCES sim/sim.cpp)
strainflow_add_plugin(replay SOURCES replay/replay.cpp)
