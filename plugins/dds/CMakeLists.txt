# DDS: the generated topic types and the helpers the sink, the driver and
# the CLI's echo share.
idlc_generate(TARGET strainflow_dds_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/strainflow_types.idl DEFAULT_EXTENSIBILITY final)
add_library(strainflow_dds STATIC dds_common.cpp)
# PRIVATE: the generated sources compile into this library only; users get
# the generated header through the include folder.
target_link_libraries(strainflow_dds PRIVATE strainflow_dds_idl PUBLIC CycloneDDS::ddsc strainflow::sdk)
target_include_directories(strainflow_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
# The generated C sources compile into this library; quiet their warnings.
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/strainflow_types.c PROPERTIES COMPILE_OPTIONS "-w")

strainflow_add_plugin(dds SOURCES dds_sink.cpp LIBS strainflow_dds)
