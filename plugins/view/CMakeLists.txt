# SPDX-License-Identifier: Apache-2.0
# The view sink: Boost.Beast HTTP + WebSocket (foxglove.websocket.v1),
# nlohmann-json, and the page with its libraries from npm (package-lock.json),
# staged into share/strainflow/view beside the build's plugin folder.
find_package(nlohmann_json 3.10 REQUIRED)

# The server and the encoders, shared by the plugin and its in-process test.
add_library(strainflow_view_server STATIC server.cpp http_session.cpp ws_session.cpp encode.cpp arm_geometry.cpp
                                            admission.cpp)
target_link_libraries(strainflow_view_server PUBLIC strainflow::sdk strainflow_estimation Boost::headers nlohmann_json::nlohmann_json
                                             Threads::Threads)
set_target_properties(strainflow_view_server PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Boost.Asio's own atomic_thread_fence, which ThreadSanitizer cannot model
# (GCC says so under -fsanitize=thread, -Wtsan); strainflow's code has no
# fence. The view's TSan test covers its hand-off, which uses none.
if(STRAINFLOW_SANITIZER STREQUAL "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(strainflow_view_server PUBLIC -Wno-tsan)
endif()

set(STRAINFLOW_VIEW_INSTALL_ROOT ${CMAKE_INSTALL_FULL_DATADIR}/strainflow/view)
strainflow_add_plugin(view SOURCES view.cpp
  LIBS strainflow_view_server ${CMAKE_DL_LIBS}
  DEFINITIONS STRAINFLOW_VIEW_INSTALL_ROOT="${STRAINFLOW_VIEW_INSTALL_ROOT}")

# The page: our files, and three.js and uPlot from node_modules (npm ci
# against the committed lock, once per change of the lock).
set(view_web ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(view_stage ${CMAKE_BINARY_DIR}/share/strainflow/view)
set(view_npm ${CMAKE_BINARY_DIR}/view-npm)
set(view_outputs)
foreach(f index.html app.js style.css)
  add_custom_command(OUTPUT ${view_stage}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${view_web}/${f} ${view_stage}/${f}
    DEPENDS ${view_web}/${f} COMMENT "view page: ${f}")
  list(APPEND view_outputs ${view_stage}/${f})
endforeach()
strainflow_npm_ci(view_npm ${view_web} ${view_npm} COPY
  three/build/three.module.js ${view_stage}/vendor/three.module.js
  three/build/three.core.js ${view_stage}/vendor/three.core.js
  uplot/dist/uPlot.esm.js ${view_stage}/vendor/uPlot.esm.js
  uplot/dist/uPlot.min.css ${view_stage}/vendor/uPlot.min.css)
set(STRAINFLOW_VIEW_NODE_MODULES ${view_npm_NODE_MODULES} CACHE INTERNAL "")
add_custom_target(view_page ALL DEPENDS ${view_outputs})
if(TARGET view_npm)
  add_dependencies(view_page view_npm)
endif()
install(DIRECTORY ${view_stage}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/strainflow/view)

if(STRAINFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
