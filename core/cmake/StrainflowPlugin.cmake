# strainflow_add_plugin(NAME SOURCES src... [LIBS lib...])
# Builds sf_NAME.so into the build's plugin folder, with hidden visibility so
# the only exported symbol is the descriptor, and installs it.
function(strainflow_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  set(target sf_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE strainflow::sdk ${ARG_LIBS})
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    OUTPUT_NAME sf_${name}
    LIBRARY_OUTPUT_DIRECTORY ${STRAINFLOW_BUILD_PLUGIN_DIR}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/strainflow/plugins)
endfunction()
