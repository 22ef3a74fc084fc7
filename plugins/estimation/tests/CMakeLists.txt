# SPDX-License-Identifier: Apache-2.0
# The estimator math against closed-form beam theory (no plugin loaded).
strainflow_test(test_estimation SOURCES test_estimation.cpp LABELS "unit")
strainflow_test(test_estimators SOURCES test_estimators.cpp LABELS "unit")
strainflow_test(test_kinematics SOURCES test_kinematics.cpp LABELS "unit")
