# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets (clang, -DSTRAINFLOW_FUZZ=ON: everything is built with
# ASan, UBSan and coverage for the fuzzer). Each is a CTest test that runs
# from its committed seed corpus (fuzz/corpus/NAME: seeds, and every input
# that once crashed it, kept as a regression test) for
# STRAINFLOW_FUZZ_SECONDS; new inputs go to the build folder, never into
# the source tree. Longer runs: fuzz/run.sh.
set(STRAINFLOW_FUZZ_SECONDS 10 CACHE STRING "Seconds each fuzz test runs")
set(STRAINFLOW_ROBOT ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml)

add_custom_target(fuzzers)
function(strainflow_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS;PLUGINS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE STRAINFLOW_ROBOT="${STRAINFLOW_ROBOT}")
  foreach(p IN LISTS ARG_PLUGINS)
    add_dependencies(fuzz_${name} ${p})
  endforeach()
  add_dependencies(fuzzers fuzz_${name})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  add_test(NAME fuzz_${name}
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
                   $<TARGET_FILE:fuzz_${name}> -max_total_time=${STRAINFLOW_FUZZ_SECONDS} -timeout=10
                   -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/ ${work}
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz_${name} PROPERTIES LABELS "fuzz" TIMEOUT 600)
  file(MAKE_DIRECTORY ${work})
endfunction()

strainflow_fuzzer(graph LIBS strainflow_model)
strainflow_fuzzer(recording LIBS strainflow::recording)
strainflow_fuzzer(mcap LIBS strainflow::mcap)
strainflow_fuzzer(mcap_flip LIBS strainflow::mcap)
target_compile_definitions(fuzz_mcap_flip PRIVATE STRAINFLOW_FUZZ_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
strainflow_fuzzer(hdf5 LIBS strainflow::hdf5)
strainflow_fuzzer(scan_csv LIBS strainflow_model PLUGINS sf_replay)
strainflow_fuzzer(calibration LIBS strainflow_model PLUGINS sf_condition)
strainflow_fuzzer(calibration_file LIBS strainflow_model)
strainflow_fuzzer(udp_packet LIBS strainflow::udp_packet)
strainflow_fuzzer(serial LIBS strainflow::serial)
strainflow_fuzzer(descriptor LIBS strainflow_model)
target_include_directories(fuzz_descriptor PRIVATE ${PROJECT_SOURCE_DIR})
strainflow_fuzzer(urdf LIBS strainflow_model strainflow_estimation)
strainflow_fuzzer(robot_pair LIBS strainflow_model strainflow_estimation)
strainflow_fuzzer(dds_block LIBS strainflow::dds)
