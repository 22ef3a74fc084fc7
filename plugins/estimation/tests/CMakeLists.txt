# SPDX-License-Identifier: Apache-2.0
# The estimator math against closed-form beam theory (no plugin loaded).
strainflow_test(test_estimation SOURCES test_estimation.cpp LABELS "unit")
strainflow_test(test_estimators SOURCES test_estimators.cpp LABELS "unit")
strainflow_test(test_kinematics SOURCES test_kinematics.cpp LABELS "unit")
# The simulator's own kinematics is what the chain for any arm is checked against.
target_include_directories(test_kinematics PRIVATE ${PROJECT_SOURCE_DIR}/daq_drivers/sim)
target_link_libraries(test_kinematics PRIVATE Eigen3::Eigen)
