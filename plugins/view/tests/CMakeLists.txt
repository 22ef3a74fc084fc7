# SPDX-License-Identifier: Apache-2.0
# The view's tests, from outside: a protocol client that shares no code with
# the page (python3-websockets), promtool on /metrics, slow and vanishing
# clients, and the page in headless Chromium (playwright-core from npm).
find_program(STRAINFLOW_DEBIAN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(view_env "")
set(robot ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml)
foreach(scenario protocol any_arm metrics slow flood)
  add_test(NAME view_${scenario}
    COMMAND ${STRAINFLOW_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/view_client.py ${scenario}
            $<TARGET_FILE:strainflow> ${robot} ${CMAKE_CURRENT_BINARY_DIR}/work-${scenario})
  set_tests_properties(view_${scenario} PROPERTIES LABELS "view;integration" TIMEOUT 180)
endforeach()

# The browser test's driver (playwright-core, its own package.json and
# lock here: a test-only package, never fetched by a plain build).
strainflow_npm_ci(view_test_npm ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/view-test-npm TEST)
find_program(STRAINFLOW_NODE node)
if(STRAINFLOW_NODE AND view_test_npm_NODE_MODULES AND STRAINFLOW_VIEW_NODE_MODULES)
  # Beside node_modules, so that `import "playwright-core"` finds it.
  configure_file(view_browser.mjs ${CMAKE_BINARY_DIR}/view-test-npm/view_browser.mjs COPYONLY)
  add_test(NAME view_browser
    COMMAND ${STRAINFLOW_NODE} ${CMAKE_BINARY_DIR}/view-test-npm/view_browser.mjs $<TARGET_FILE:strainflow> ${robot}
            ${CMAKE_CURRENT_BINARY_DIR}/work-browser ${CMAKE_BINARY_DIR}/view-screenshot.png)
  set_tests_properties(view_browser PROPERTIES LABELS "view;integration;browser" TIMEOUT 180)
  add_test(NAME view_browser_any_arm
    COMMAND ${STRAINFLOW_NODE} ${CMAKE_BINARY_DIR}/view-test-npm/view_browser.mjs $<TARGET_FILE:strainflow>
            ${PROJECT_SOURCE_DIR}/pipeline_configs/robots/planar_two_link.yaml ${CMAKE_CURRENT_BINARY_DIR}/work-browser-any
            ${CMAKE_BINARY_DIR}/view-screenshot-any-arm.png any)
  set_tests_properties(view_browser_any_arm PROPERTIES LABELS "view;integration;browser" TIMEOUT 180)
endif()

# In process, under ThreadSanitizer too: a producer thread handing batches
# through the Feed while the server's thread drains them to a client.
strainflow_test(test_view_server SOURCES test_view_server.cpp LABELS "unit;tsan;view")
target_link_libraries(test_view_server PRIVATE strainflow_view_server)
