# SPDX-License-Identifier: Apache-2.0
# The replay driver alone (the plugin harness) and in the engine.
strainflow_test(test_replay SOURCES test_replay.cpp LABELS "unit")
add_dependencies(test_replay sf_replay sf_null)
