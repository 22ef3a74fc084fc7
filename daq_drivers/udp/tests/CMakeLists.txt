# SPDX-License-Identifier: Apache-2.0
# The udp driver alone, in the plugin harness, fed hand-built packets.
strainflow_test(test_udp_driver SOURCES test_udp_driver.cpp LABELS "unit")
target_link_libraries(test_udp_driver PRIVATE strainflow::udp_packet)
add_dependencies(test_udp_driver sf_udp)
