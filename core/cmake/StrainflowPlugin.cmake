# SPDX-License-Identifier: Apache-2.0
# strainflow_add_plugin(NAME SOURCES src... [LIBS lib...] [DEFINITIONS d...]
#                       [OUTPUT_DIRECTORY dir] [NO_INSTALL])
# Builds sf_NAME.so (into the build's plugin folder unless OUTPUT_DIRECTORY
# says otherwise), exporting the descriptor and no other symbol (hidden
# visibility and a version script), and installs it unless NO_INSTALL (test
# and benchmark plugins).
# The same file serves the strainflow tree and, installed, drivers built
# out of tree against find_package(strainflow).
include(GNUInstallDirs)

function(strainflow_add_plugin name)
  cmake_parse_arguments(ARG "NO_INSTALL" "OUTPUT_DIRECTORY" "SOURCES;LIBS;DEFINITIONS" ${ARGN})
  if(NOT ARG_OUTPUT_DIRECTORY)
    if(STRAINFLOW_BUILD_PLUGIN_DIR)
      set(ARG_OUTPUT_DIRECTORY ${STRAINFLOW_BUILD_PLUGIN_DIR})
    else()
      set(ARG_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/plugins)
    endif()
  endif()
  set(target sf_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE strainflow::sdk ${ARG_LIBS})
  target_compile_definitions(${target} PRIVATE ${ARG_DEFINITIONS})
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    OUTPUT_NAME sf_${name}
    LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT_DIRECTORY}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  # Hidden visibility leaves out what the plugin's own code defines, but not
  # what it instantiates of libraries that declare default visibility (std::,
  # Boost, Eigen), nor the static libraries linked in: a version script
  # exports the descriptor and nothing else, as abi.h promises.
  set(map ${CMAKE_BINARY_DIR}/strainflow_plugin.map)
  if(NOT EXISTS ${map})
    file(WRITE ${map} "{ global: sf_get_plugin_descriptor; local: *; };\n")
  endif()
  # nodelete: dlclose leaves the plugin mapped, as its exported C++ unique
  # symbols made it before, so what its libraries keep for the process's
  # life (Cyclone DDS's) stays reachable, and a plugin loaded anew is the
  # same one.
  target_link_options(${target} PRIVATE "LINKER:--version-script=${map}" "LINKER:-z,nodelete")
  set_property(TARGET ${target} APPEND PROPERTY LINK_DEPENDS ${map})
  if(NOT ARG_NO_INSTALL)
    install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/strainflow/plugins)
  endif()
endfunction()

# strainflow_add_conformance_test(TEST_NAME PLUGIN_TARGET [ARGS arg...])
# A CTest test running the driver conformance suite on the plugin.
function(strainflow_add_conformance_test test_name plugin_target)
  cmake_parse_arguments(ARG "" "" "ARGS;ENVIRONMENT" ${ARGN})
  add_test(NAME ${test_name}
           COMMAND ${STRAINFLOW_CONFORMANCE} $<TARGET_FILE:${plugin_target}> --robot ${STRAINFLOW_DEFAULT_ROBOT} ${ARG_ARGS})
  set_tests_properties(${test_name} PROPERTIES LABELS "conformance" TIMEOUT 120)
  if(ARG_ENVIRONMENT)
    set_tests_properties(${test_name} PROPERTIES ENVIRONMENT "${ARG_ENVIRONMENT}")
  endif()
endfunction()
