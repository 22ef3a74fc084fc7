# SPDX-License-Identifier: Apache-2.0
# The estimator math against closed-form beam theory (no plugin loaded).
strainflow_test(test_estimation SOURCES test_estimation.cpp LABELS "unit")
strainflow_test(test_estimators SOURCES test_estimators.cpp LABELS "unit")
# The calibration file's reader and writer against numbers written here.
strainflow_test(test_calibration_file SOURCES test_calibration_file.cpp LABELS "unit")
strainflow_test(test_section SOURCES test_section.cpp LABELS "unit")
