# SPDX-License-Identifier: Apache-2.0
# The Python module `strainflow` (pybind11), built against Debian's
# /usr/bin/python3 and its numpy (a python3 earlier on PATH may be another
# interpreter without Debian's packages). In the build: build/python;
# installed where Debian's python3 finds it.
set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for")
find_package(pybind11 CONFIG)
if(NOT pybind11_FOUND)
  message(WARNING "pybind11 not found (Debian pybind11-dev): the Python module is not built")
  return()
endif()
pybind11_add_module(strainflow_python MODULE strainflow_module.cpp)
# pybind11 links with -flto; =auto lets GCC run its LTRANS jobs in parallel
# instead of warning that it runs them one after another.
target_link_options(strainflow_python PRIVATE -flto=auto)
set_target_properties(strainflow_python PROPERTIES OUTPUT_NAME strainflow LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(strainflow_python PRIVATE strainflow_model strainflow_formats)
add_dependencies(strainflow_python sf_condition sf_lagrange sf_ko sf_poly sf_modal sf_chain sf_global)
# Debian's python3 reads /usr/lib/python3/dist-packages (the package) and
# /usr/local/lib/pythonX.Y/dist-packages (a local install).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(STRAINFLOW_PYTHON_DIR lib/python3/dist-packages)
else()
  set(STRAINFLOW_PYTHON_DIR lib/python${PYTHON_VERSION_MAJOR}.${PYTHON_VERSION_MINOR}/dist-packages)
endif()
install(TARGETS strainflow_python LIBRARY DESTINATION ${STRAINFLOW_PYTHON_DIR})

if(STRAINFLOW_BUILD_TESTS)
  add_test(NAME python_module
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python STRAINFLOW_CLI=$<TARGET_FILE:strainflow>
            STRAINFLOW_ROBOT=${PROJECT_SOURCE_DIR}/pipeline_configs/robots/unlv_three_link_urdf.yaml
            STRAINFLOW_EXAMPLES=${PROJECT_SOURCE_DIR}/examples MPLBACKEND=Agg
            STRAINFLOW_TEST_PLUGIN_DIR=${STRAINFLOW_TEST_PLUGIN_DIR}
            ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
            --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-work)
  set_tests_properties(python_module PROPERTIES LABELS "integration;python" TIMEOUT 600)
endif()
