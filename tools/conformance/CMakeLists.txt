# SPDX-License-Identifier: Apache-2.0
# The driver conformance suite (installed, for out-of-tree drivers too).
add_executable(strainflow-conformance conformance.cpp)
target_link_libraries(strainflow-conformance PRIVATE strainflow_model)
install(TARGETS strainflow-conformance RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
