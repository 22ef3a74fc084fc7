# SPDX-License-Identifier: Apache-2.0
# The condition stage alone: its formulas, and the plugin in the harness.
strainflow_test(test_condition SOURCES test_condition.cpp LABELS "unit")
add_dependencies(test_condition sf_condition sf_lagrange sf_chain sf_global)
