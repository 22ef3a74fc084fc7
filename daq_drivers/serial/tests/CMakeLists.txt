# SPDX-License-Identifier: Apache-2.0
# The serial wire formats against their published definitions, and the
# driver against a board emulator on a pseudo-terminal (serial_board,
# also the benchmark's board).
add_executable(serial_board serial_board.cpp)
target_link_libraries(serial_board PRIVATE strainflow::serial)
set_target_properties(serial_board PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
strainflow_test(test_serial_wire SOURCES test_serial_wire.cpp LABELS "unit")
target_link_libraries(test_serial_wire PRIVATE strainflow::serial)
strainflow_test(test_serial SOURCES test_serial.cpp LABELS "integration")
target_compile_definitions(test_serial PRIVATE SERIAL_BOARD="$<TARGET_FILE:serial_board>")
add_dependencies(test_serial strainflow serial_board sf_serial sf_csv sf_null)
# The conformance suite, with the emulator as the board behind the port
# (the robot's 41 scan channels after t, as text at 1 kHz).
add_test(NAME conformance_serial
         COMMAND sh -c "\"$0\" --link \"$1\" --channels 41 --rate 1000 --scans 20000 & b=$!; i=0; \
while [ ! -L \"$1\" ] && [ $i -lt 200 ]; do sleep 0.05; i=$((i+1)); done; \
\"$2\" \"$3\" --robot \"$4\" --set device=\"$1\"; rc=$?; kill $b; exit $rc"
                 $<TARGET_FILE:serial_board> ${CMAKE_CURRENT_BINARY_DIR}/conformance.tty
                 $<TARGET_FILE:strainflow-conformance> $<TARGET_FILE:sf_serial> ${STRAINFLOW_DEFAULT_ROBOT})
set_tests_properties(conformance_serial PROPERTIES LABELS "conformance" TIMEOUT 120)
# Its counters across threads, in-process (what the ThreadSanitizer build runs).
strainflow_test(test_serial_threads SOURCES test_serial_threads.cpp LABELS "unit;tsan")
target_compile_definitions(test_serial_threads PRIVATE SERIAL_BOARD="$<TARGET_FILE:serial_board>")
add_dependencies(test_serial_threads serial_board sf_serial)
